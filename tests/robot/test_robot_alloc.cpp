// The robot model's hot functions allocate nothing: operator new / malloc counted and
// Eigen's run-time malloc check armed around repeated calls (AllocationGuard).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <thread>

#include "firmware/robot/dynamics.hpp"
#include "firmware/robot/joint_limits.hpp"
#include "firmware/robot/kinematics.hpp"
#include "tests/robot/robot_test_helpers.hpp"
#include "tests/support/alloc_counter.hpp"

namespace needle::robot {
namespace {

TEST(RobotModelAllocations, HotFunctionsAllocateNothing) {
  const DynamicsParameters& model = med7_cad_parameters();
  const DynamicsParameters& truth = iiwa7_parameters();
  const JointLimits& limits = lbr_med7_limits();  // first call (static init) outside the guard
  const Pose tool = test::test_needle_tool();
  test::RandomJointStates random(3);
  constexpr int kCalls = 200;
  JointVector q[kCalls], qd[kCalls], qdd[kCalls];
  for (int n = 0; n < kCalls; ++n) {
    q[n] = random.position();
    qd[n] = random.velocity();
    qdd[n] = random.acceleration();
  }

  double sink = 0.0;  // keeps the optimiser from dropping the calls
  {
    needle::test::AllocationGuard guard;
    for (int n = 0; n < kCalls; ++n) {
      const Pose flange = flange_pose(q[n]);
      const Pose at_tool = tool_pose(q[n], tool);
      const ToolKinematics k = tool_kinematics(q[n], tool);
      sink += flange.position_m.sum() + at_tool.rotation.sum() + k.geometric_jacobian.sum();
      sink += geometric_jacobian(q[n], tool).sum() + analytic_jacobian_zyx(q[n], tool).sum();
      sink += euler_zyx_abc_rad(at_tool.rotation).sum() +
              orientation_error_rad(flange.rotation, at_tool.rotation).sum();
      sink += static_cast<double>(is_valid_pose(tool));
      for (const DynamicsParameters* p : {&model, &truth}) {
        sink += inverse_dynamics(*p, q[n], qd[n], qdd[n]).sum() + mass_matrix(*p, q[n]).sum();
        sink += coriolis_times_qd(*p, q[n], qd[n]).sum() + gravity_torque(*p, q[n]).sum();
        sink += bias_torque(*p, q[n], qd[n]).sum() + friction_torque(*p, qd[n]).sum();
        sink += mass_matrix_with_rotors(*p, q[n]).sum() +
                inverse_dynamics_with_drives(*p, q[n], qd[n], qdd[n]).sum();
        sink += forward_dynamics(*p, q[n], qd[n], qdd[n]).sum();
        sink += potential_energy_J(*p, q[n]) + kinetic_energy_J(*p, q[n], qd[n]);
      }
      sink += static_cast<double>(check_position(limits, q[n]).joint +
                                  check_velocity(limits, qd[n]).joint);
      sink += clamp_symmetric(qdd[n], limits.acceleration_rad_s2).sum();
    }
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_TRUE(std::isfinite(sink));
}

// Negative control of the counter itself: it sees new and (where wrapped) malloc on the armed
// thread, and not what another thread allocates meanwhile.
TEST(AllocationCounter, SeesThisThreadsAllocationsOnly) {
  {
    needle::test::AllocationGuard guard;
    auto* volatile p = new int(3);
    EXPECT_EQ(guard.count(), 1u);
    delete p;
    if (needle::test::counts_malloc()) {
      void* volatile m = std::malloc(16);
      EXPECT_EQ(guard.count(), 2u);
      std::free(m);
    }
  }
  std::atomic<int> stage{0};
  std::thread other([&stage] {  // started before arming: std::thread allocates its state
    while (stage.load() == 0) std::this_thread::yield();
    delete new double(1.0);
    stage.store(2);
  });
  {
    needle::test::AllocationGuard guard;
    stage.store(1);
    while (stage.load() != 2) std::this_thread::yield();
    EXPECT_EQ(guard.count(), 0u) << "another thread's allocation was counted";
  }
  other.join();
}

}  // namespace
}  // namespace needle::robot
