#include "firmware/mpc/box_face_solve.hpp"

#include "firmware/mpc/face_riccati.hpp"
#include "firmware/mpc/horizon_model.hpp"
#include "firmware/mpc/qp_certificate.hpp"

namespace needle::mpc::detail {
namespace {

constexpr double kHalfTs2 = 0.5 * kTs * kTs;

// Position rows q_1..q_length held on the limit of `side` (+1 upper, -1 lower).
struct HeldPrefix {
  int length = 0;
  double side = 0.0;
};

// The warm start's prefix: its multipliers are zero, or non-zero exactly on q_1..q_K, one side.
bool warm_prefix(const JointWarmStart& warm, HeldPrefix& prefix) {
  prefix = HeldPrefix{};
  for (int i = 0; i < kStateRows; ++i) {
    const double y = warm.multipliers(i);
    if (y == 0.0) continue;
    const double side = y > 0.0 ? 1.0 : -1.0;
    if (i != 2 * prefix.length || (prefix.length > 0 && side != prefix.side)) return false;
    prefix.side = side;
    ++prefix.length;
  }
  // The shift repeats the last stage's multipliers, a guess for the stage it adds: that row starts
  // free and joins if the face's minimiser leaves it (a joint oscillating on its limit holds it in
  // every other cycle).
  if (prefix.length == kN) --prefix.length;
  return true;
}

// u_0..u_{K-1} from q_{k+1} = side m_{2k}, in forced_rows' arithmetic (the rows then meet their
// limits to rounding). False if one leaves the box.
bool apply_prefix(const JointProblem& p, const HeldPrefix& prefix, HorizonInputs& u) {
  double q = 0.0, qd = 0.0;  // the inputs' part of the state
  for (int k = 0; k < prefix.length; ++k) {
    const double target = prefix.side * p.row_limit(2 * k) - p.free_response(2 * k);
    const double uk = (target - q - kTs * qd) / kHalfTs2;
    if (!(std::fabs(uk) <= p.input_limit)) return false;
    u(k) = uk;
    q += kTs * qd + kHalfTs2 * uk;
    qd += kTs * uk;
  }
  return true;
}

// The prefix rows' multipliers from the stationarity of the inputs they fix (the other inputs do
// not move them): g_k + sum_{i=k}^{K-1} y_i dq_{i+1}/du_k = 0, dq_{i+1}/du_k = Ts^2 (i - k + 1/2),
// from k = K - 1 down with the running sums L = sum_{i>k} y_i and M = sum_{i>k} (i - k - 1) y_i.
void prefix_multipliers(const HeldPrefix& prefix, const HorizonInputs& g, HorizonRows& y) {
  y.setZero();
  double sum = 0.0, moment = 0.0;
  for (int k = prefix.length - 1; k >= 0; --k) {
    const double lambda = 2.0 * (-g(k) / (kTs * kTs) - moment - 1.5 * sum);
    moment += sum;
    sum += lambda;
    y(2 * k) = lambda;
  }
}

// The first free input that the segment u -> u + d takes past its bound: true with t in [0, 1)
// and the input, false if u + d stays in the box.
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

// The input on a bound (from `first` on) whose gradient points most into the box beyond the
// tolerance (at the upper bound g_k <= 0 is optimal, at the lower g_k >= 0), or -1.
int most_inward_fixed_input(const HorizonInputs& u, const HorizonInputs& g, const bool (&fixed)[kN],
                            int first, double tolerance) {
  int worst = -1;
  double worst_g = tolerance;
  for (int k = first; k < kN; ++k) {
    if (!fixed[k]) continue;
    const double inward = u(k) > 0.0 ? g(k) : -g(k);
    if (inward > worst_g) {
      worst_g = inward;
      worst = k;
    }
  }
  return worst;
}

enum class RowCheck { kHold, kPrefixGrows, kLeft };

// After a face step: every row within its limit (to the primal tolerance); or the next position
// row q_{K+1} beyond the prefix's limit (any side when K = 0), which then joins the prefix (rows
// after it may be beyond theirs too: the prefix's inputs move them); or another row left.
RowCheck check_rows(const JointProblem& p, const HorizonRows& rows, HeldPrefix& prefix) {
  bool any_beyond = false;
  for (int i = 0; i < kStateRows; ++i)
    any_beyond = any_beyond || std::fabs(rows(i)) > p.row_limit(i) + gen::kPrimalTolerance;
  if (!any_beyond) return RowCheck::kHold;
  const int next = 2 * prefix.length;
  if (next >= kStageRows) return RowCheck::kLeft;
  const double side = rows(next) > 0.0 ? 1.0 : -1.0;
  const bool next_beyond = std::fabs(rows(next)) > p.row_limit(next) + gen::kPrimalTolerance &&
                           (prefix.length == 0 || side == prefix.side);
  if (!next_beyond) return RowCheck::kLeft;
  prefix.side = side;
  ++prefix.length;
  return RowCheck::kPrefixGrows;
}

}  // namespace

bool accept_face_point(const JointProblem& p, const HorizonInputs& u, const HorizonRows& y,
                       const HorizonRows& rows, const HorizonInputs& gradient,
                       const HorizonInputs& lagrangian_gradient, double tolerance,
                       JointSolution& out) {
  const QpCertificate certificate = certify_evaluated(p, u, y, rows, gradient);
  const double objective = objective_value(p, u, rows);
  if (!certificate_accepts(certificate, objective)) return false;
  out.inputs = u;
  out.multipliers = y;
  out.objective = objective;
  out.primal_residual = std::fmax(0.0, certificate.max_row_violation);
  out.stationarity_residual = projected_gradient_norm(u, lagrangian_gradient, p.input_limit) /
                              tolerance * gen::kStationarityTolerance;
  out.suboptimality_bound = certificate.suboptimality_bound;
  out.status = p.softened ? SolveStatus::kStateConstraintsSoftened : SolveStatus::kConverged;
  return true;
}

bool solve_on_box_faces(const JointProblem& p, const JointWarmStart& warm, double tolerance,
                        JointSolution& out) {
  const double a = p.input_limit;
  HeldPrefix prefix;
  if (!warm_prefix(warm, prefix)) return false;
  HorizonInputs u = project_box(warm.inputs, a);
  if (!apply_prefix(p, prefix, u)) return false;
  bool fixed[kN];
  for (int k = 0; k < kN; ++k) fixed[k] = k < prefix.length || std::fabs(u(k)) >= a;
  const RowPenalties no_penalties{};  // the rows are not in the objective of this method
  HorizonRows rows, y;
  HorizonInputs g, d;
  objective_gradient(p, u, rows, g);
  for (int change = 0; change <= kMaxFaceChanges; ++change) {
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
    const RowCheck row_check = check_rows(p, rows, prefix);
    if (row_check == RowCheck::kLeft) return false;
    if (row_check == RowCheck::kPrefixGrows) {  // primal step: the row joins, its input follows
      fixed[prefix.length - 1] = true;
      if (!apply_prefix(p, prefix, u)) return false;
      objective_gradient(p, u, rows, g);
      continue;
    }
    const int released = most_inward_fixed_input(u, g, fixed, prefix.length, tolerance);
    if (released >= 0) {  // dual step
      fixed[released] = false;
      continue;
    }
    prefix_multipliers(prefix, g, y);
    if (prefix.length > 0 && prefix.side * y(2 * (prefix.length - 1)) < 0.0) {
      --prefix.length;  // dual step: the last held row leaves, its input is free
      fixed[prefix.length] = false;
      continue;
    }
    HorizonInputs lagrangian_gradient = g;
    if (prefix.length > 0) {
      HorizonInputs row_part;
      adjoint_rows(y, row_part);
      lagrangian_gradient += row_part;
    }
    return accept_face_point(p, u, y, rows, g, lagrangian_gradient, tolerance, out);
  }
  return false;
}

}  // namespace needle::mpc::detail
