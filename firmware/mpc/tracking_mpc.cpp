#include "firmware/mpc/tracking_mpc.hpp"

#include <cmath>

#include "firmware/mpc/fast_gradient.hpp"

namespace needle::mpc {
namespace {

template <typename Matrix>
bool all_within(const Matrix& m, double bound) {
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      if (!(std::fabs(m(r, c)) <= bound)) return false;  // also rejects NaN
  return true;
}

TrackingMpc g_controller;

}  // namespace

bool mpc_inputs_valid(const JointState& x, const ReferenceStates& xr, const ReferenceInputs& ur) {
  return all_within(x.head<kJoints>(), kMaxAbsPosition_rad) &&
         all_within(x.tail<kJoints>(), kMaxAbsVelocity_rad_per_s) &&
         all_within(xr.leftCols<kJoints>(), kMaxAbsPosition_rad) &&
         all_within(xr.rightCols<kJoints>(), kMaxAbsVelocity_rad_per_s) &&
         all_within(ur, kMaxAbsAcceleration_rad_per_s2);
}

MpcStep TrackingMpc::step(const JointState& x, const ReferenceStates& xr,
                          const ReferenceInputs& ur) {
  MpcStep result;
  if (!mpc_inputs_valid(x, xr, ur)) return result;
  result.status = SolveStatus::kConverged;
  for (int j = 0; j < kJoints; ++j) {
    const auto js = static_cast<std::size_t>(j);
    const JointProblem problem =
        build_joint_problem(j, x(j), x(kJoints + j), xr.col(j), xr.col(kJoints + j), ur.col(j));
    JointSolution& solution = solutions_[js];
    if (solver_ == MpcSolver::kFastGradient)
      solve_joint_fgm(j, problem, warm_[js], solution);
    else
      solve_joint(problem, warm_[js], solution);
    shift_into_warm_start(solution, warm_[js]);
    result.input(j) = solution.inputs(0);
    JointReport& report = result.joints[js];
    report.status = solution.status;
    report.newton_iterations = solution.newton_iterations;
    report.outer_iterations = solution.outer_iterations;
    report.primal_residual = solution.primal_residual;
    report.stationarity_residual = solution.stationarity_residual;
    report.objective = solution.objective;
    report.suboptimality_bound = solution.suboptimality_bound;
    if (static_cast<int>(solution.status) > static_cast<int>(result.status))
      result.status = solution.status;
    if (solution.newton_iterations > result.max_newton_iterations)
      result.max_newton_iterations = solution.newton_iterations;
  }
  return result;
}

void TrackingMpc::reset() {
  for (JointWarmStart& w : warm_) w.valid = false;
}

void TrackingMpc::set_solver(MpcSolver solver) {
  if (is_valid(solver)) solver_ = solver;
  reset();
}

MpcStep mpc_step(const JointState& x, const ReferenceStates& xr, const ReferenceInputs& ur) {
  return g_controller.step(x, xr, ur);
}

void mpc_reset() { g_controller.reset(); }

}  // namespace needle::mpc
