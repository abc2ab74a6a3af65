// Self-test of the tracking MPC on the Cortex-M7: two cases whose answers are clear analytically.
//  1. At rest on a constant reference: the optimum is U = 0 (V = 0), found by the unconstrained
//  path.
//  2. At rest, the reference 1 rad ahead of every joint over the whole horizon: the position
//     weight (1e6) dominates, so every joint accelerates at its limit, u_0 = +qdd_max.
#include "firmware/mpc/tracking_mpc.hpp"
#include "firmware/target/cortex_m7/selftests.hpp"

namespace {
needle::mpc::TrackingMpc g_selftest_mpc;  // static storage: the solver's arrays stay off the stack
}

bool selftest_mpc() {
  using namespace needle::mpc;
  JointState x = JointState::Zero();
  ReferenceStates xr = ReferenceStates::Zero();
  const ReferenceInputs ur = ReferenceInputs::Zero();
  for (int j = 0; j < needle::kJoints; ++j) {
    x(j) = 0.1 * j;
    xr.col(j).setConstant(0.1 * j);
  }
  const MpcStep rest = g_selftest_mpc.step(x, xr, ur);
  bool ok = rest.status == SolveStatus::kConverged && rest.input.cwiseAbs().maxCoeff() < 1e-12;
  g_selftest_mpc.reset();
  for (int j = 0; j < needle::kJoints; ++j) xr.col(j).array() += 1.0;
  const MpcStep step = g_selftest_mpc.step(x, xr, ur);
  ok = ok && step.status == SolveStatus::kConverged;
  for (int j = 0; j < needle::kJoints; ++j)
    ok = ok && step.input(j) == generated::kAccelerationLimit_rad_per_s2[j];
  return ok;
}
