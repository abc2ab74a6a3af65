#include "firmware/mpc/fast_gradient.hpp"

#include <cmath>

#include "firmware/mpc/horizon_model.hpp"

namespace needle::mpc {
namespace {

void project(HorizonInputs& u, double a) { u = u.cwiseMax(-a).cwiseMin(a); }

// max_i |s_i| - m_i (> 0: a row is violated; NaN propagates as a violation).
double worst_row_excess(const HorizonRows& rows, const HorizonRows& limit) {
  double worst = -INFINITY;
  for (int i = 0; i < kStateRows; ++i) {
    const double excess = std::fabs(rows(i)) - limit(i);
    if (!(excess <= worst)) worst = excess;
  }
  return worst;
}

}  // namespace

void solve_box_qp_fgm(const JointProblem& p, const HorizonInputs& start, int iterations,
                      FgmResult& out, double* trace_objective) {
  const double a = p.input_limit;
  const double step = 1.0 / generated::kHessianLipschitz;
  const double momentum = generated::kFgmMomentum;  // (sqrt L - sqrt mu) / (sqrt L + sqrt mu)
  HorizonRows rows;
  HorizonInputs g;
  // The first projected gradient step from z bounds the initial term of the certificate.
  HorizonInputs z = start;
  project(z, a);
  detail::objective_gradient(p, z, rows, g);
  HorizonInputs u = z - step * g;
  project(u, a);
  if (trace_objective != nullptr) trace_objective[0] = joint_objective(p, u);
  HorizonInputs u_previous = u, extrapolated = u;
  for (int k = 1; k < iterations; ++k) {
    detail::objective_gradient(p, extrapolated, rows, g);
    u_previous = u;
    u = extrapolated - step * g;
    project(u, a);
    extrapolated = u + momentum * (u - u_previous);
    if (trace_objective != nullptr) trace_objective[k] = joint_objective(p, u);
  }
  out.inputs = u;
  out.objective = joint_objective(p, u);
  out.iterations = iterations < 1 ? 1 : iterations;
}

void solve_joint_fgm(int joint, const JointProblem& p, const JointWarmStart& warm,
                     JointSolution& out) {
  // The certified count of this joint's box (a joint out of range: the largest count).
  const int iterations = joint >= 0 && joint < kJoints ? generated::kFgmCertifiedIterations[joint]
                                                       : generated::kFgmCertifiedIterationsMax;
  FgmResult fgm;
  solve_box_qp_fgm(p, warm.valid ? warm.inputs : HorizonInputs::Zero(), iterations, fgm);
  HorizonRows rows;
  HorizonInputs gradient;
  detail::objective_gradient(p, fgm.inputs, rows, gradient);
  const double violation = worst_row_excess(rows, p.row_limit);
  out.inputs = fgm.inputs;
  out.multipliers.setZero();
  out.objective = detail::objective_value(p, fgm.inputs, rows);
  out.primal_residual = violation > 0.0 ? violation : 0.0;
  out.stationarity_residual = 0.0;  // not computed: the a-priori count is the certificate
  out.suboptimality_bound = generated::kFgmSuboptimality;
  out.newton_iterations = fgm.iterations;
  out.outer_iterations = 0;
  if (!(violation <= generated::kPrimalTolerance))
    out.status = SolveStatus::kStateRowsViolated;  // NaN too
  else
    out.status = p.softened ? SolveStatus::kStateConstraintsSoftened : SolveStatus::kConverged;
}

}  // namespace needle::mpc
