#pragma once
// Tracking MPC of the 7 joints, called once per 5 ms control cycle. Each joint's QP is solved by
// solve_joint (joint_qp.hpp, the default) or, when so configured, by the fast-gradient method with
// its a-priori iteration count (solve_joint_fgm, fast_gradient.hpp); the solution, shifted by one
// step, warm-starts the next cycle.
#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "firmware/common/dimensions.hpp"
#include "firmware/mpc/joint_qp.hpp"

namespace needle::mpc {

using JointState = Eigen::Matrix<double, 2 * kJoints, 1>;  // (q_1..q_7, qd_1..qd_7)
using JointInput = Eigen::Matrix<double, kJoints, 1>;      // qdd_1..qdd_7
using ReferenceStates =
    Eigen::Matrix<double, kHorizon + 1, 2 * kJoints, Eigen::RowMajor>;  // xr_0..xr_N
using ReferenceInputs =
    Eigen::Matrix<double, kHorizon, kJoints, Eigen::RowMajor>;  // ur_0..ur_{N-1}

// Sanity ranges of the inputs: anything beyond is treated as corrupt data, not as a target.
inline constexpr double kMaxAbsPosition_rad = 10.0;
inline constexpr double kMaxAbsVelocity_rad_per_s = 50.0;
inline constexpr double kMaxAbsAcceleration_rad_per_s2 = 1000.0;

// Which per-joint solver TrackingMpc runs (README.md, Solver).
enum class MpcSolver : std::uint8_t {
  kNewton = 0,  // augmented Lagrangian + projected Newton + active-set polish (solve_joint)
  kFastGradient =
      1,  // a-priori certified FGM on the input box, state rows checked (solve_joint_fgm)
};
inline constexpr bool is_valid(MpcSolver s) {
  return s == MpcSolver::kNewton || s == MpcSolver::kFastGradient;
}

struct JointReport {
  SolveStatus status = SolveStatus::kInvalidInput;
  int newton_iterations = 0;
  int outer_iterations = 0;
  double primal_residual = 0.0;
  double stationarity_residual = 0.0;
  double objective = 0.0;
  double suboptimality_bound = 0.0;  // certificate: V - V* <= this
};

struct MpcStep {
  JointInput input = JointInput::Zero();  // u_0 of each joint (zero if the inputs were invalid)
  SolveStatus status = SolveStatus::kInvalidInput;  // worst over the joints (largest value)
  int max_newton_iterations = 0;                    // worst joint this cycle
  std::array<JointReport, kJoints> joints{};
};

// True when every entry is finite and within the sanity ranges above.
bool mpc_inputs_valid(const JointState& x, const ReferenceStates& xr, const ReferenceInputs& ur);

class TrackingMpc {
 public:
  // Solves all joints for state x and previewed references; invalid data leaves the warm start
  // untouched and returns kInvalidInput with zero input.
  MpcStep step(const JointState& x, const ReferenceStates& xr, const ReferenceInputs& ur);
  // Forgets the warm start (e.g. after a supervisor hold).
  void reset();
  // Selects the solver of the following steps and forgets the warm start; an invalid value
  // leaves the current solver (the controller validates it before).
  void set_solver(MpcSolver solver);
  MpcSolver solver() const { return solver_; }
  // The full horizon solution of joint j from the last step (for logging and tests).
  const JointSolution& last_solution(int joint) const {
    return solutions_[static_cast<std::size_t>(joint)];
  }

 private:
  std::array<JointWarmStart, kJoints> warm_{};
  std::array<JointSolution, kJoints> solutions_{};
  MpcSolver solver_ = MpcSolver::kNewton;
};

// The firmware's controller instance (static storage) for the control loop.
MpcStep mpc_step(const JointState& x, const ReferenceStates& xr, const ReferenceInputs& ur);
void mpc_reset();

}  // namespace needle::mpc
