#include "firmware/mpc/box_face_solve.hpp"

#include "firmware/mpc/face_riccati.hpp"
#include "firmware/mpc/horizon_model.hpp"
#include "firmware/mpc/qp_certificate.hpp"

namespace needle::mpc::detail {
namespace {

// The first free input the segment u -> u + d takes past its bound: true with t in [0, 1) and the
// input, false if u + d stays in the box.
bool first_blocking_bound(const HorizonInputs& u, const HorizonInputs& d, const bool (&fixed)[kN],
                          double a, double& t_block, int& blocking) {
  t_block = 1.0;
  blocking = -1;
  for (int k = 0; k < kN; ++k) {
    if (fixed[k] || !(std::fabs(u(k) + d(k)) > a)) continue;
    const double t = ((d(k) > 0.0 ? a : -a) - u(k)) / d(k);
    if (t < t_block) {
      t_block = t;
      blocking = k;
    }
  }
  return blocking >= 0;
}

// The fixed input whose gradient points most into the box beyond the tolerance (at the upper
// bound g_k <= 0 is optimal, at the lower g_k >= 0), or -1.
int most_inward_fixed_input(const HorizonInputs& u, const HorizonInputs& g, const bool (&fixed)[kN],
                            double tolerance) {
  int worst = -1;
  double worst_g = tolerance;
  for (int k = 0; k < kN; ++k) {
    if (!fixed[k]) continue;
    const double inward = u(k) > 0.0 ? g(k) : -g(k);
    if (inward > worst_g) {
      worst_g = inward;
      worst = k;
    }
  }
  return worst;
}

}  // namespace

bool accept_box_point(const JointProblem& p, const HorizonInputs& u, const HorizonRows& rows,
                      const HorizonInputs& gradient, double tolerance, JointSolution& out) {
  if (!(max_row_violation(rows, p.row_limit) <= 0.0)) return false;
  out.inputs = u;
  out.multipliers.setZero();
  out.primal_residual = 0.0;
  out.stationarity_residual =
      projected_gradient_norm(u, gradient, p.input_limit) / tolerance * gen::kStationarityTolerance;
  out.objective = objective_value(p, u, rows);
  const QpCertificate certificate =
      certify_evaluated(p, out.inputs, out.multipliers, rows, gradient);
  out.suboptimality_bound = certificate.suboptimality_bound;
  if (!certificate_accepts(certificate, out.objective)) return false;
  out.status = p.softened ? SolveStatus::kStateConstraintsSoftened : SolveStatus::kConverged;
  return true;
}

bool solve_on_box_faces(const JointProblem& p, const HorizonInputs& start, double tolerance,
                        JointSolution& out) {
  const double a = p.input_limit;
  HorizonInputs u = project_box(start, a);
  bool fixed[kN];
  for (int k = 0; k < kN; ++k) fixed[k] = std::fabs(u(k)) >= a;
  RowPenalties no_penalties{};  // the rows are not in the objective of this method
  HorizonRows rows;
  HorizonInputs g, d;
  objective_gradient(p, u, rows, g);
  for (int change = 0; change <= kMaxBoxFaceChanges; ++change) {
    if (!face_newton_direction(no_penalties, fixed, g, d)) return false;
    double t = 1.0;
    int blocking = -1;
    if (first_blocking_bound(u, d, fixed, a, t, blocking)) {  // primal step: fix it and go on
      u += t * d;
      u(blocking) = d(blocking) > 0.0 ? a : -a;
      fixed[blocking] = true;
      u = project_box(u, a);  // rounding of the step
      objective_gradient(p, u, rows, g);
      continue;
    }
    u += d;
    objective_gradient(p, u, rows, g);
    const int released = most_inward_fixed_input(u, g, fixed, tolerance);
    if (released < 0) return accept_box_point(p, u, rows, g, tolerance, out);
    fixed[released] = false;  // dual step
  }
  return false;
}

}  // namespace needle::mpc::detail
