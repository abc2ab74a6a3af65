#include "firmware/mpc/joint_qp.hpp"

#include <algorithm>
#include <cmath>

#include "firmware/mpc/active_set_polish.hpp"
#include "firmware/mpc/box_face_solve.hpp"
#include "firmware/mpc/horizon_model.hpp"
#include "firmware/mpc/joint_qp_internal.hpp"
#include "firmware/mpc/projected_newton.hpp"
#include "firmware/mpc/qp_certificate.hpp"

// The outer loop of the joint QP solver (joint_qp.hpp): the unconstrained optimum, the face
// method from the warm start (box_face_solve.cpp), the augmented-Lagrangian multiplier updates
// around the projected Newton inner solver (projected_newton.cpp) and the exact polish
// (active_set_polish.cpp), the softening of limits x_0 cannot meet, and the certificate of every
// returned solution.
namespace needle::mpc {
namespace {

namespace gen = generated;
using detail::accept_face_point;
using detail::AlPoint;
using detail::clamp;
using detail::evaluate;
using detail::forced_rows;
using detail::kN;
using detail::kTs;
using detail::max_of;
using detail::max_row_violation;
using detail::objective_gradient;
using detail::polish_active_set;
using detail::project_box;
using detail::projected_gradient_norm;
using detail::projected_newton_step;
using detail::RowMajorHessian;

constexpr double kHalfTs2 = 0.5 * kTs * kTs;
// Newton steps of one inner problem before handing over to the multiplier update and the polish
// (which then mostly finishes: 15 or 10 cost more steps and outer rounds in the oracle scenarios).
constexpr int kMaxInnerSteps = 25;
constexpr int kMaxStalledSteps = 4;  // Newton steps in a row without progress before handing over
constexpr double kNegligibleDecrease = gen::kCertifiedRelativeSuboptimality;  // of phi, per step

// x in joint j's terminal set X_f (README.md, "Terminal braking set").
bool in_terminal_set(int joint, double q, double qd) {
  const double q_max = gen::kPositionLimit_rad[joint];
  if (!(std::fabs(q) <= q_max && std::fabs(qd) <= gen::kVelocityLimit_rad_per_s[joint]))
    return false;
  for (int e = 0; e < kBrakingRows; ++e)
    if (!(std::fabs(q + gen::kBrakingLookahead_s[e] * qd) <=
          q_max + gen::kBrakingOffset_rad[joint * kBrakingRows + e]))
      return false;
  return true;
}

// A row limit widened to the braking trajectory's value where that exceeds it by more than the
// primal tolerance (softened). Within the tolerance it stays: a state a rounding beyond its limit
// is pulled back by the first input (Ts^2 / 2 a >= 1e-5 rad against 1e-11), where a limit widened
// to it let a joint held on its limit creep outwards by up to the tolerance per step.
double widened(double limit, double braking_value, bool& softened) {
  if (!(braking_value > limit + gen::kPrimalTolerance)) return limit;
  softened = true;
  return braking_value;
}

// The softening rule (README.md, "Status semantics"): the braking trajectory from x_0 - moving
// towards the nearer position limit, full braking, and once the velocity is small the position is
// held (u = -2 qd / Ts reverses it); moving away from it (or q = 0), braking without reversal
// (u = -qd / Ts, an exact stop once |qd| <= a Ts) - has the smallest excursion towards the limit
// approached and ends at rest when the horizon allows. Each row limit is widened to it: position
// rows to its largest |q| so far (its way back after the stop is not forced on the QP).
void widen_for_braking(double q0_rad, double qd0_rad_per_s, JointProblem& p) {
  const double q_max = p.row_limit(0), qd_max = p.row_limit(1);
  double q_brake = q0_rad, qd_brake = qd0_rad_per_s, q_excursion = 0.0;
  for (int k = 0; k < kN; ++k) {
    const bool towards_nearer_limit = qd_brake * q_brake > 0.0;
    const double u_brake =
        clamp((towards_nearer_limit ? -2.0 : -1.0) * qd_brake / kTs, -p.input_limit, p.input_limit);
    q_brake += kTs * qd_brake + kHalfTs2 * u_brake;
    qd_brake += kTs * u_brake;
    q_excursion = max_of(q_excursion, std::fabs(q_brake));
    p.row_limit(2 * k) = widened(q_max, q_excursion, p.softened);
    p.row_limit(2 * k + 1) = widened(qd_max, std::fabs(qd_brake), p.softened);
  }
  for (int e = 0; e < kBrakingRows; ++e) {
    const int i = kStageRows + e;
    const double b_brake = std::fabs(q_brake + gen::kBrakingLookahead_s[e] * qd_brake);
    p.row_limit(i) = widened(p.row_limit(i), b_brake, p.softened);
  }
}

// 1. The unconstrained optimum, if it meets every limit, is the exact solution (true: `out` is
// complete). One evaluation of its rows and grad V serves the limit check, the stationarity
// residual, V(U) and the certificate.
bool accept_unconstrained_optimum(const JointProblem& p, const HorizonInputs& unconstrained,
                                  double tolerance, JointSolution& out) {
  if (!(unconstrained.cwiseAbs().maxCoeff() <= p.input_limit)) return false;
  HorizonRows rows;
  HorizonInputs gradient;
  objective_gradient(p, unconstrained, rows, gradient);
  if (!(max_row_violation(rows, p.row_limit) <= 0.0)) return false;
  return accept_face_point(p, unconstrained, HorizonRows::Zero(), rows, gradient, gradient,
                           tolerance, out);
}

// The first iterate: the box projection of the unconstrained optimum, or of the warm start if
// that is better.
void start_iterate(const JointProblem& p, const HorizonRows& rho_rows,
                   const HorizonRows& y_over_rho, const JointWarmStart& warm,
                   const HorizonInputs& unconstrained, AlPoint& pt, AlPoint& trial) {
  evaluate(p, rho_rows, y_over_rho, project_box(unconstrained, p.input_limit), pt);
  if (warm.valid) {
    evaluate(p, rho_rows, y_over_rho, project_box(warm.inputs, p.input_limit), trial);
    if (trial.value < pt.value) pt = trial;
  }
}

// The inner problem of one multiplier update by projected Newton steps (counted in
// newton_iterations, capped in total); true if its projected gradient met the tolerance.
// stationarity: the last projected-gradient norm computed.
bool minimise_inner_problem(const JointProblem& p, const HorizonRows& rho_rows,
                            const HorizonRows& y_over_rho, double tolerance, AlPoint& pt,
                            AlPoint& trial, int& newton_iterations, double& stationarity) {
  // A few steps in a row without real progress end the inner loop and hand over to the
  // multiplier update and the exact polish: steps that decrease phi by less than
  // kNegligibleDecrease of its value (what the certificate could never tell apart), and steps
  // that raise it (the full projected step is accepted with a rounding slack, so at the rounding
  // floor two iterates can alternate). With penalties ~1e11, rho times the rounding of a row near
  // 3 rad leaves ~1e-4 in the gradient: a joint held on its position limit crawled to the Newton
  // cap in steps of 1e-8 to 4e-8 of the value.
  int stalled_steps = 0;
  const int step_cap = std::min(gen::kMaxNewtonIterations, newton_iterations + kMaxInnerSteps);
  while (newton_iterations < step_cap) {
    stationarity = projected_gradient_norm(pt.u, pt.gradient, p.input_limit);
    if (stationarity <= tolerance) return true;
    ++newton_iterations;
    const double previous_value = pt.value;
    if (!projected_newton_step(p, rho_rows, y_over_rho, pt, trial)) return false;
    if (pt.value < previous_value - kNegligibleDecrease * std::fabs(previous_value)) {
      stalled_steps = 0;
    } else if (++stalled_steps >= kMaxStalledSteps) {
      return false;
    }
  }
  return false;
}

// Residual of primal feasibility and complementarity together: s - Pi(s + y/rho) = 0 iff
// s is feasible and y is a valid multiplier for it (y != 0 only on a row at its limit).
double multiplier_residual(const JointProblem& p, const HorizonRows& y_over_rho,
                           const AlPoint& pt) {
  double primal = 0.0;
  for (int i = 0; i < kStateRows; ++i) {
    const double z = pt.rows(i) + y_over_rho(i);
    primal = max_of(primal, std::fabs(pt.rows(i) - clamp(z, -p.row_limit(i), p.row_limit(i))));
  }
  return primal;
}

// Every returned solution carries its duality-gap certificate; "converged" requires it. One
// evaluation of the rows and grad V at U gives V(U) and the certificate.
void finish_solution(const JointProblem& p, const HorizonInputs& u, const HorizonRows& y,
                     double primal, double stationarity, double tolerance, bool converged,
                     JointSolution& out) {
  out.inputs = u;
  out.multipliers = y;
  out.primal_residual = primal;
  out.stationarity_residual = stationarity / tolerance * gen::kStationarityTolerance;
  HorizonRows final_rows;
  HorizonInputs final_gradient;
  objective_gradient(p, out.inputs, final_rows, final_gradient);
  out.objective = detail::objective_value(p, out.inputs, final_rows);
  const QpCertificate certificate =
      certify_evaluated(p, out.inputs, out.multipliers, final_rows, final_gradient);
  out.suboptimality_bound = certificate.suboptimality_bound;
  converged = converged && certificate_accepts(certificate, out.objective);
  if (!converged)
    out.status = SolveStatus::kIterationCap;
  else
    out.status = p.softened ? SolveStatus::kStateConstraintsSoftened : SolveStatus::kConverged;
}

}  // namespace

JointProblem build_joint_problem(int joint, double q0_rad, double qd0_rad_per_s,
                                 const HorizonPoints& q_ref, const HorizonPoints& qd_ref,
                                 const HorizonInputs& u_ref) {
  JointProblem p;
  const double q_max = gen::kPositionLimit_rad[joint];
  const double qd_max = gen::kVelocityLimit_rad_per_s[joint];
  p.input_limit = gen::kAccelerationLimit_rad_per_s2[joint];
  p.input_reference = u_ref;
  const double eq0 = q0_rad - q_ref(0), eqd0 = qd0_rad_per_s - qd_ref(0);
  p.constant = gen::kStageWeightQ * eq0 * eq0 + gen::kStageWeightQd * eqd0 * eqd0;
  for (int k = 0; k < kN; ++k) {
    p.free_response(2 * k) = q0_rad + (k + 1) * kTs * qd0_rad_per_s;
    p.free_response(2 * k + 1) = qd0_rad_per_s;
    p.reference(2 * k) = q_ref(k + 1);
    p.reference(2 * k + 1) = qd_ref(k + 1);
    p.row_weight(2 * k) = gen::kWeightQ[k];
    p.row_weight(2 * k + 1) = gen::kWeightQd[k];
    p.row_limit(2 * k) = q_max;
    p.row_limit(2 * k + 1) = qd_max;
  }
  // Terminal braking rows b_e = q_N + c_e qd_N: no cost, limit q_max + d_e.
  for (int e = 0; e < kBrakingRows; ++e) {
    const int i = kStageRows + e;
    const double c = gen::kBrakingLookahead_s[e];
    p.free_response(i) = p.free_response(kStageRows - 2) + c * p.free_response(kStageRows - 1);
    p.reference(i) = 0.0;
    p.row_weight(i) = 0.0;
    p.row_limit(i) = q_max + gen::kBrakingOffset_rad[joint * kBrakingRows + e];
  }
  // From a state in X_f the braking trajectory stays within every limit (README.md, "Status
  // semantics"): nothing to widen, the simulation is skipped.
  if (!in_terminal_set(joint, q0_rad, qd0_rad_per_s)) widen_for_braking(q0_rad, qd0_rad_per_s, p);
  return p;
}

double joint_objective(const JointProblem& p, const HorizonInputs& u) {
  HorizonRows rows;
  forced_rows(u, rows);
  rows += p.free_response;
  return detail::objective_value(p, u, rows);
}

void solve_joint(const JointProblem& p, const JointWarmStart& warm, JointSolution& out) {
  AlPoint pt, trial;
  HorizonRows y = HorizonRows::Zero();
  // Penalties start at the generated values and grow where the outer loop stalls (below).
  HorizonRows rho_rows = Eigen::Map<const HorizonRows>(gen::kPenalty);
  // Gradient of V at U = 0 is the QP's linear term f; it scales the stationarity tolerance.
  HorizonInputs linear;  // f of 0.5 U'HU + f'U
  detail::linear_term(p, linear);
  const double tolerance =
      gen::kStationarityTolerance * std::fmax(1.0, linear.cwiseAbs().maxCoeff());
  const RowMajorHessian h_inverse(gen::kHessianInverse);
  const HorizonInputs unconstrained = -(h_inverse * linear);
  out.newton_iterations = 0;
  out.outer_iterations = 0;
  if (accept_unconstrained_optimum(p, unconstrained, tolerance, out)) return;
  // 2. The shifted previous solution holds no state row, a prefix of position rows or a run of
  // velocity rows: the active-set method on the faces from its face (box_face_solve.hpp).
  if (warm.valid && detail::solve_on_box_faces(p, warm, tolerance, out)) return;

  // 3. Augmented Lagrangian on the state rows, projected Newton on the input box.
  if (warm.valid) y = warm.multipliers;
  HorizonRows y_over_rho = y.cwiseQuotient(rho_rows);  // refreshed whenever y or rho changes
  start_iterate(p, rho_rows, y_over_rho, warm, unconstrained, pt, trial);
  bool converged = false;
  double primal = 0.0, stationarity = 0.0;
  double previous_primal = INFINITY, rho_growth = 1.0;
  constexpr double kMaxPenaltyGrowth = 1e6;
  // The polish's exact point replaces the iterate: its rows met up to rounding, stationary.
  auto take_polished_point = [&]() {
    pt = trial;
    primal = std::fmax(0.0, max_row_violation(pt.rows, p.row_limit));
    stationarity = 0.0;
  };
  for (int outer = 0; outer < gen::kMaxOuterIterations && !converged; ++outer) {
    const bool inner_done = minimise_inner_problem(p, rho_rows, y_over_rho, tolerance, pt, trial,
                                                   out.newton_iterations, stationarity);
    primal = multiplier_residual(p, y_over_rho, pt);
    // Multiplier update y <- rho (z - Pi(z)); the gradient at pt is then the Lagrangian's.
    y = (pt.excess.array() * rho_rows.array()).matrix();
    ++out.outer_iterations;
    converged = inner_done && primal <= gen::kPrimalTolerance;
    if (!converged && polish_active_set(p, rho_rows, linear, pt, tolerance, trial, y)) {
      take_polished_point();
      converged = true;
    }
    if (!converged && out.newton_iterations >= gen::kMaxNewtonIterations) break;
    // A row whose multiplier must balance a much larger cost gradient (e.g. the velocity limit
    // against the 1e6 position weight when the target is far) gains only rho * excess per update:
    // when the residual did not shrink by 4, raise the penalties tenfold (bounded).
    if (!converged && primal > 0.25 * previous_primal && rho_growth < kMaxPenaltyGrowth) {
      rho_rows *= 10.0;
      rho_growth *= 10.0;
    }
    previous_primal = primal;
    if (!converged) {
      y_over_rho = y.cwiseQuotient(rho_rows);
      evaluate(p, rho_rows, y_over_rho, pt.u, pt);
    }
  }
  finish_solution(p, pt.u, y, primal, stationarity, tolerance, converged, out);
  // Converged by the loop's residuals, yet not certified: on a small objective (V* ~ 1e-5, a joint
  // tracking closely) the residuals of the penalised point leave a gap above rel V* + abs. The
  // exact solve on the point's active set closes it.
  if (converged && out.status == SolveStatus::kIterationCap &&
      polish_active_set(p, rho_rows, linear, pt, tolerance, trial, y)) {
    take_polished_point();
    finish_solution(p, pt.u, y, primal, stationarity, tolerance, true, out);
  }
}

void shift_into_warm_start(const JointSolution& s, JointWarmStart& warm) {
  warm.inputs.head(kN - 1) = s.inputs.tail(kN - 1);
  warm.inputs(kN - 1) = s.inputs(kN - 1);
  // Stage rows move one stage ahead (the last stage's repeated); the braking rows stay at N.
  warm.multipliers.head(kStageRows - 2) = s.multipliers.segment(2, kStageRows - 2);
  warm.multipliers.segment(kStageRows - 2, 2) = s.multipliers.segment(kStageRows - 2, 2);
  warm.multipliers.tail(kBrakingRows) = s.multipliers.tail(kBrakingRows);
  warm.valid = s.status != SolveStatus::kInvalidInput;
}

}  // namespace needle::mpc
