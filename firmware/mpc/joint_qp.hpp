#pragma once
// One joint's condensed tracking QP and its solver (the 7 joints decouple).
//
// Decision U = (u_0..u_{N-1}); predicted rows s = (q_1, qd_1, ..., q_N, qd_N, b_0..b_{K-1}) = s0 +
// S U with the terminal braking rows b_e = q_N + c_e qd_N (c_e generated, the same for every
// joint).
//   V(U) = sum_{k<N} |x_k - xr_k|_Q^2 + |u_k - ur_k|_R^2 + |x_N - xr_N|_Qf^2   (no factor 1/2)
//   subject to |u_k| <= a (simple bounds), |s_i| <= m_i (general rows: k = 1..N, then the braking
//   rows with m = q_max + d_e, which make x_N lie in a braking-invariant set, README.md).
//
// Solver (why not a pure fast-gradient method: the input box makes H (cond 1.9e4) unavoidable
// in any first-order formulation; measured FGM + AL needed ~1e4 iterations per QP):
//  1. The unconstrained optimum -H^-1 grad V(0) (H^-1 generated offline); if it satisfies all
//     limits it is the exact optimum (no iteration).
//  2. Otherwise the state rows enter an augmented Lagrangian (method of multipliers, penalty per
//     row from codegen, raised tenfold per outer update where the residual did not shrink by 4,
//     at most 1e6 times; multipliers warm-started), and each inner problem
//        min_{|U|<=a} V(U) + sum_i rho_i/2 dist^2(s_i + y_i/rho_i, [-m_i, m_i])
//     is solved by a projected Newton method (Bertsekas 1982): gradient projection onto the
//     input box identifies the bounds, the step on the free inputs is scaled by the inverse of
//     the face Hessian, and an Armijo search along the projection arc keeps descent.
//     After each multiplier update the active set it implies (bounds hit, rows with y != 0) is
//     solved exactly and kept only if it passes the KKT test (feasible, multipliers of the right
//     sign, projected Lagrangian gradient below tolerance). The exact solve is a null-space
//     method (Householder QR of the active rows): the position rows at the end of the horizon
//     are nearly dependent and a Schur-complement solve squared their condition number. Rows
//     that depend on bound-fixed inputs only (a degenerate vertex, typical while braking onto a
//     position limit) leave the equality system; their multipliers follow from the bound signs.
//     If the exact solve puts a free input outside the box, the first bound met on the way to it
//     is added and the solve repeated (a primal active-set step, at most N times).
//  3. If the state rows cannot be met from x_0 (the maximal-braking trajectory already leaves
//     them), each such row's limit is widened to that trajectory's |s_i| (documented softening,
//     status kStateConstraintsSoftened); the braking trajectory is then feasible.
//  4. Every returned solution carries a duality-gap certificate (qp_certificate.hpp); the status
//     is converged only if it proves the generated suboptimality tolerance.
#include <Eigen/Core>
#include <cstdint>

#include "firmware/common/dimensions.hpp"
#include "firmware/mpc/generated/mpc_constants.hpp"

namespace needle::mpc {

inline constexpr int kHorizon = generated::kHorizon;
inline constexpr int kStageRows = 2 * kHorizon;               // (q_k, qd_k), k = 1..N
inline constexpr int kBrakingRows = generated::kBrakingRows;  // b_e = q_N + c_e qd_N
inline constexpr int kStateRows = kStageRows + kBrakingRows;
static_assert(kHorizon == needle::kHorizonSteps,
              "generated MPC constants do not match dimensions.hpp");
static_assert(generated::kJoints == needle::kJoints,
              "generated MPC constants do not match dimensions.hpp");
static_assert(generated::kSamplePeriod_s == needle::kSamplePeriod_s,
              "generated MPC constants do not match dimensions.hpp");

using HorizonInputs = Eigen::Matrix<double, kHorizon, 1>;
using HorizonRows =
    Eigen::Matrix<double, kStateRows, 1>;  // interleaved (q_k, qd_k), k = 1..N, then b_e
using HorizonPoints = Eigen::Matrix<double, kHorizon + 1, 1>;  // k = 0..N

enum class SolveStatus : std::uint8_t {
  kConverged = 0,                 // KKT residuals below tolerance and the duality-gap certificate
                                  // proves V - V* <= eps_rel V* + eps_abs (generated)
  kStateConstraintsSoftened = 1,  // the same on widened state limits (x_0 cannot meet them)
  kIterationCap = 2,              // caps reached; the best iterate (input-feasible) is returned
  kInvalidInput = 3,              // non-finite or out-of-range data; nothing was solved
  kStateRowsViolated = 4,         // fast-gradient solver only (fast_gradient.hpp): its box
                                  // solution leaves a state row; not a command of full quality
};

// The QP of one joint at one control step.
struct JointProblem {
  HorizonRows free_response;  // s0: rows with U = 0
  HorizonRows reference;      // reference of each row
  HorizonRows row_weight;     // Q (Qf at k = N) per row
  HorizonRows row_limit;      // m_i (possibly widened, see softened)
  HorizonInputs input_reference;
  double input_limit = 0.0;  // a
  double constant = 0.0;     // k = 0 state term (x_0 is fixed)
  bool softened = false;
};

struct JointWarmStart {
  HorizonInputs inputs = HorizonInputs::Zero();
  HorizonRows multipliers = HorizonRows::Zero();
  bool valid = false;
};

struct JointSolution {
  HorizonInputs inputs = HorizonInputs::Zero();
  HorizonRows multipliers = HorizonRows::Zero();  // of the state rows, sign: + on upper limits
  double objective = 0.0;                         // V(U) including the constant k = 0 term
  double primal_residual = 0.0;                   // max state-row violation (rad or rad/s)
  double stationarity_residual = 0.0;  // max |projected gradient of the Lagrangian|, relative
  double suboptimality_bound =
      0.0;                    // duality-gap certificate: V(U) - V* <= this (qp_certificate.hpp)
  int newton_iterations = 0;  // total inner iterations (0: the unconstrained optimum or the
                              // face method from the warm start; the fast-gradient solver: its
                              // gradient steps)
  int outer_iterations = 0;   // multiplier updates
  SolveStatus status = SolveStatus::kIterationCap;
};

// The stage k - 1 (0-based) a row belongs to: q_k, qd_k at k - 1, the braking rows at N - 1. A row
// depends on the inputs u_0..u_stage only.
constexpr int row_stage(int row) { return row < kStageRows ? row / 2 : kHorizon - 1; }

// Builds joint j's problem; q_ref/qd_ref hold k = 0..N, u_ref k = 0..N-1.
JointProblem build_joint_problem(int joint, double q0_rad, double qd0_rad_per_s,
                                 const HorizonPoints& q_ref, const HorizonPoints& qd_ref,
                                 const HorizonInputs& u_ref);

// V(U) of a problem (with the constant term).
double joint_objective(const JointProblem& problem, const HorizonInputs& inputs);

// Solves; `warm` seeds the iterate when valid. Does not modify `warm`.
void solve_joint(const JointProblem& problem, const JointWarmStart& warm, JointSolution& solution);

// Shifts a solution by one step into next cycle's warm start (last input and rows repeated).
void shift_into_warm_start(const JointSolution& solution, JointWarmStart& warm);

}  // namespace needle::mpc
