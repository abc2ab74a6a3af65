#pragma once
// An independent exact solver for one joint's MPC QP, for tests only (dynamic Eigen, heap).
// The QP is built by propagating the state-space model x_{k+1} = A x_k + B u_k step by step
// (the oracle's conventions block), not from the generated condensed matrices, and solved by the
// dual active-set method of Goldfarb and Idnani (1983): start at the unconstrained minimiser,
// add the most violated constraint, drop constraints whose multiplier would turn negative.
// Each step solves the equality-constrained subproblem afresh (no factorisation updates), which
// is slow but simple enough to trust.
#include <Eigen/Dense>
#include <vector>

#include "firmware/common/dimensions.hpp"

namespace needle::mpc::test {

// min 0.5 U'HU + f'U + constant  s.t.  G U <= h, scaled so that the objective equals the MPC's
// V(U) (no factor 1/2 in V, so H = 2 sum B_k'QB_k + 2R I) including the k = 0 state term.
struct DenseQp {
  Eigen::MatrixXd hessian;
  Eigen::VectorXd linear;
  double constant = 0.0;
  Eigen::MatrixXd constraint_matrix;  // G
  Eigen::VectorXd constraint_bound;   // h
};

struct JointLimits {
  double input_limit = 0.0;            // |u_k| <= a
  Eigen::VectorXd position_limit_rad;  // N entries: |q_k| <= for k = 1..N
  Eigen::VectorXd velocity_limit_rad_per_s;
  // Terminal braking rows |q_N + c_e qd_N| <= braking_limit_rad(e) (empty: none, the oracle's QP).
  Eigen::VectorXd braking_lookahead_s;
  Eigen::VectorXd braking_limit_rad;
};

// The braking rows of firmware/mpc/README.md ("Terminal braking set") written out from the text
// for one joint's limits: c_e = (e + 1) c_max / K with c_max = max over the joints of qd_max /
// qdd_max, limit q_max + d_e with d_0 = 0, d_e = d_{e-1} + (c_e - c_{e-1}) qdd_max c_{e-1}.
void add_braking_rows(int rows, double c_max, double q_max, double qdd_max, JointLimits& limits);

// Weights and horizon of the oracle's conventions (Q = diag(1e6, 2e-3), R = 2e-3, Qf = 1e-3 diag(1,
// 0.1)).
struct TrackingWeights {
  double q = 1e6, qd = 2e-3, r = 2e-3, q_terminal = 1e-3, qd_terminal = 1e-4;
  double sample_period_s = kSamplePeriod_s;
  int horizon = 30;
};

// Builds the condensed QP of one joint; q_ref, qd_ref hold k = 0..N, u_ref k = 0..N-1.
// Constraint rows: u upper, u lower, then for k = 1..N: q upper, q lower, qd upper, qd lower, then
// each braking row upper, lower.
DenseQp build_dense_qp(const TrackingWeights& w, double q0, double qd0,
                       const Eigen::VectorXd& q_ref, const Eigen::VectorXd& qd_ref,
                       const Eigen::VectorXd& u_ref, const JointLimits& limits);

struct DenseQpSolution {
  bool solved = false;  // false: infeasible or iteration limit
  Eigen::VectorXd inputs;
  double objective = 0.0;      // 0.5 U'HU + f'U + constant
  double max_violation = 0.0;  // max (G U - h)_+
  double kkt_residual = 0.0;   // |H U + f + G_A' lambda|_inf
  int iterations = 0;
  int active_constraints = 0;
  Eigen::VectorXd multipliers;  // one per row of G (zero where inactive), >= 0
};

DenseQpSolution solve_dense_qp(const DenseQp& qp);

// The documented softening of the firmware (firmware/mpc/README.md), written out from the text:
// the braking trajectory from x_0 (towards the nearer position limit u_k = clamp(-2 qd_k / Ts, -a,
// a), otherwise u_k = clamp(-qd_k / Ts, -a, a)); every row limit is widened to that trajectory's
// largest |q| so far, its |qd_k| and its |q_N + c_e qd_N| where that exceeds the limit by more
// than the primal tolerance (1e-11).
JointLimits soften_for_braking(const TrackingWeights& w, double q0, double qd0,
                               const JointLimits& limits, bool& softened);

}  // namespace needle::mpc::test
