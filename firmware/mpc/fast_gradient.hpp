#pragma once
// Fast gradient method (Nesterov's constant-step scheme for strongly convex functions) on the
// input-box-only QP  min_{|U|<=a} V(U)  of one joint: the state rows are not projected. It is the
// method with an a-priori certificate (Richter, Jones, Morari 2012): from any start z in the
// box, one projected gradient step gives U_0 with V(U_0) - V*_box + mu/2 |U_0 - U*|^2 <=
// L/2 |z - U*|^2 <= L/2 D^2 (D^2 = 4 N a^2, the box diameter), and then
//   V(U_k) - V*_box <= (1 - sqrt(mu/L))^k L/2 D^2,
// so generated::kFgmCertifiedIterations[joint] gradient steps (the smallest k with
// (1 - sqrt(mu/L))^(k-1) L/2 D^2 <= eps, mu and L the extreme eigenvalues of H, codegen/mpc) reach
// eps = generated::kFgmSuboptimality for every admissible state and reference. If the result also
// meets the state rows it is as good for the full problem (V*_box <= V*).
// Two uses: solve_box_qp_fgm (the method itself, for tests and benchmarks) and solve_joint_fgm,
// the per-cycle solver TrackingMpc runs when configured with MpcSolver::kFastGradient.
#include "firmware/mpc/joint_qp.hpp"

namespace needle::mpc {

struct FgmResult {
  HorizonInputs inputs = HorizonInputs::Zero();
  double objective = 0.0;  // V(U) including the constant term
  int iterations = 0;      // gradient evaluations (the first projected gradient step included)
};

// Runs exactly `iterations` gradient steps (>= 1) from `start` (projected onto the box).
// `trace_objective`, if given, receives V after each step (entry k for step k + 1) so that tests
// can find the first step below a tolerance; it must hold `iterations` entries.
void solve_box_qp_fgm(const JointProblem& p, const HorizonInputs& start, int iterations,
                      FgmResult& out, double* trace_objective = nullptr);

// Joint `joint`'s QP by exactly generated::kFgmCertifiedIterations[joint] gradient steps from the
// warm start (the certificate covers any start in the box; zero when the warm start is invalid).
// Then the state rows of the result are checked:
//  - all within their limits (up to generated::kPrimalTolerance): U is feasible for the full QP
//    and V(U) - V* <= V(U) - V*_box <= kFgmSuboptimality, status kConverged
//    (kStateConstraintsSoftened when the problem's limits were widened, joint_qp.hpp);
//  - otherwise kStateRowsViolated: the box optimum is not admissible (a state row or a braking
//    row is active), and the supervisor must not take it as a command of full quality.
// suboptimality_bound = kFgmSuboptimality (a priori, for the box QP); multipliers are zero.
void solve_joint_fgm(int joint, const JointProblem& p, const JointWarmStart& warm,
                     JointSolution& out);

}  // namespace needle::mpc
