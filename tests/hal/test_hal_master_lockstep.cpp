// Master and simulated nodes over the in-process bus, lockstep: full start-up (boot, SDO
// configuration, NMT start, CiA 402 enable), 2000 SYNC cycles with zero lost, rejected or
// unexpected frames, tracker samples at 60 Hz, and a torque command that moves a joint exactly
// as the plant's analytic solution with the protocol's one-period delay predicts.
#include <gtest/gtest.h>

#include <cmath>

#include "firmware/can/bus_layout.hpp"
#include "hal/robot/robot_interface.hpp"
#include "tests/hal/node_host_thread.hpp"

namespace needle::hal {
namespace {

using can::cia402::DriveState;

RobotInterfaceConfig lockstep_config() {
  RobotInterfaceConfig c;
  c.feedback_timeout_us = 2'000'000;  // lockstep: waiting is the synchronisation
  return c;
}

TEST(HalMasterLockstep, StartUpEnableAndTwoThousandCleanCycles) {
  InProcessBus bus;
  test::NodeHostThread nodes(bus);
  CanPort& port = bus.open_port();
  RobotInterface robot(port, lockstep_config());
  nodes.start();
  ASSERT_EQ(robot.start_up(), HardwareReturn::kOk);

  double now_s = 0.0;
  robot.request_enable(true);
  ASSERT_EQ(robot.run_until_drives(DriveState::kOperationEnabled, now_s), HardwareReturn::kOk);
  const int enable_cycles = static_cast<int>(std::lround(now_s / 0.005));
  EXPECT_LE(enable_cycles, 6) << "shutdown, switch on, enable: one cycle each plus the delay";

  // Joint A4 gets 0.05 Nm from cycle k0 on; the others hold 0.
  JointState state;
  JointCommand command;
  const int k0 = 100;
  std::array<double, 2001> q4{};
  int tracker_samples = 0;
  std::uint8_t last_sequence = 0;
  for (int k = 0; k < 2000; ++k, now_s += 0.005) {
    ASSERT_EQ(robot.read(now_s, state), HardwareReturn::kOk) << "cycle " << k;
    ASSERT_TRUE(state.complete);
    q4[static_cast<std::size_t>(k)] = state.position_rad[3];
    can::TrackerSample sample;
    while (robot.next_tracker_sample(sample)) {
      if (tracker_samples > 0) {
        EXPECT_EQ(static_cast<std::uint8_t>(last_sequence + 1), sample.sequence);
      }
      last_sequence = sample.sequence;
      ++tracker_samples;
      EXPECT_TRUE(sample.pose_valid);
    }
    command.torque_Nm[3] = k >= k0 ? 0.05 : 0.0;
    ASSERT_EQ(robot.write(command), HardwareReturn::kOk);
  }
  const RobotHealth health = robot.health();
  EXPECT_EQ(health.master.rejects.total(), 0u);
  EXPECT_EQ(health.master.unexpected, 0u);
  EXPECT_EQ(health.master.missing_feedback, 0u);
  EXPECT_EQ(health.master.sdo_timeouts, 0u);
  EXPECT_EQ(health.master.sdo_aborts, 0u);
  EXPECT_EQ(health.port.rx_dropped, 0u);
  EXPECT_EQ(health.tracker.incomplete, 0u);
  EXPECT_EQ(health.tracker.rejects.total(), 0u);
  EXPECT_TRUE(health.all_nodes_alive);
  EXPECT_TRUE(health.drives_enabled);
  for (double age : health.heartbeat_age_s) EXPECT_LE(age, 0.05 + 1e-9);

  // Command sent after SYNC k is actuated from SYNC k+1 and seen in the feedback of SYNC k+2.
  // Plant: J v' = tau - b v (J = 0.5, b = 0.2), from rest: q(t) = tau/b (t - J/b (1 - e^{-bt/J})).
  const double J = 0.5, b = 0.2, tau = 0.05, Ts = 0.005;
  for (int k = k0; k < 2000; k += 97) {
    const double t = (k - (k0 + 1)) * Ts;
    const double expected = t <= 0 ? 0.0 : tau / b * (t - J / b * (1 - std::exp(-b * t / J)));
    EXPECT_NEAR(q4[static_cast<std::size_t>(k)] - q4[0], expected, 1.0e-6) << "cycle " << k;
  }
  EXPECT_DOUBLE_EQ(q4[static_cast<std::size_t>(k0 + 1)], q4[0])
      << "no motion before the command acts";

  nodes.stop();
  EXPECT_EQ(nodes.host().counters().unexpected, 0u);
  // Every sample the tracker sent arrived; 60 Hz over the node clock (+-1 for the phase).
  EXPECT_EQ(static_cast<std::uint32_t>(tracker_samples), nodes.host().tracker().samples_sent());
  EXPECT_NEAR(tracker_samples, nodes.host().now_s() * 60.0, 1.0);
  EXPECT_NEAR(nodes.host().now_s(), now_s, 1e-9)
      << "node clock = master clock (+1 period) in lockstep";
  for (int j = 0; j < kJoints; ++j) {
    EXPECT_EQ(nodes.host().drive(j).counters().rejects.total(), 0u) << j;
    EXPECT_EQ(nodes.host().drive(j).counters().missed_commands, 0u) << j;
    EXPECT_EQ(nodes.host().drive(j).counters().emcy_sent, 0u) << j;
  }
}

TEST(HalMasterLockstep, ShutDownDisablesEveryDrive) {
  InProcessBus bus;
  test::NodeHostThread nodes(bus);
  CanPort& port = bus.open_port();
  RobotInterface robot(port, lockstep_config());
  nodes.start();
  ASSERT_EQ(robot.start_up(), HardwareReturn::kOk);
  double now_s = 0.0;
  robot.request_enable(true);
  ASSERT_EQ(robot.run_until_drives(DriveState::kOperationEnabled, now_s), HardwareReturn::kOk);
  ASSERT_EQ(robot.shut_down(now_s), HardwareReturn::kOk);
  nodes.stop();
  for (int j = 0; j < kJoints; ++j) {
    EXPECT_EQ(nodes.host().drive(j).state_machine().state(), DriveState::kSwitchOnDisabled);
    EXPECT_EQ(nodes.host().drive(j).nmt_state(), can::cia301::NmtState::kPreOperational);
  }
}

TEST(HalMasterLockstep, PositionModeFollowsTheTarget) {
  InProcessBus bus;
  test::NodeHostThread nodes(bus);
  CanPort& port = bus.open_port();
  RobotInterfaceConfig config = lockstep_config();
  config.master.mode = can::cia402::ModeOfOperation::kCyclicSynchronousPosition;
  RobotInterface robot(port, config);
  nodes.start();
  ASSERT_EQ(robot.start_up(), HardwareReturn::kOk);
  double now_s = 0.0;
  robot.request_enable(true);
  ASSERT_EQ(robot.run_until_drives(DriveState::kOperationEnabled, now_s), HardwareReturn::kOk);
  JointState state;
  JointCommand command;
  command.position_rad[1] = 0.1;
  for (int k = 0; k < 600; ++k) {
    now_s += 0.005;
    ASSERT_EQ(robot.read(now_s, state), HardwareReturn::kOk);
    ASSERT_EQ(robot.write(command), HardwareReturn::kOk);
  }
  EXPECT_NEAR(state.position_rad[1], 0.1, 1e-3);
  EXPECT_EQ(robot.health().master.rejects.total(), 0u);
  for (int j = 0; j < kJoints; ++j) {
    EXPECT_EQ(robot.master().feedback()[static_cast<std::size_t>(j)].mode_display, 8);
  }
}

TEST(HalMasterLockstep, RefusesNonFiniteAndOverLimitCommands) {
  InProcessBus bus;
  test::NodeHostThread nodes(bus);
  CanPort& port = bus.open_port();
  RobotInterface robot(port, lockstep_config());
  nodes.start();
  ASSERT_EQ(robot.start_up(), HardwareReturn::kOk);
  double now_s = 0.0;
  robot.request_enable(true);
  ASSERT_EQ(robot.run_until_drives(DriveState::kOperationEnabled, now_s), HardwareReturn::kOk);
  JointState state;
  JointCommand command;
  ASSERT_EQ(robot.read(now_s += 0.005, state), HardwareReturn::kOk);
  // One refused value must not silence the other six drives (their command watchdogs would
  // fault them one by one): all seven RPDOs go out, each "quick stop" with zero torque.
  for (const double bad : {41.0 /* A7 limit 40 Nm */, std::nan("")}) {
    command.torque_Nm[1] = 10.0;
    command.torque_Nm[6] = bad;
    const std::uint64_t sent_before = port.counters().tx_frames;
    EXPECT_EQ(robot.write(command), HardwareReturn::kError);
    EXPECT_EQ(port.counters().tx_frames, sent_before + kJoints) << "every drive gets its RPDO";
    ASSERT_EQ(robot.read(now_s += 0.005, state), HardwareReturn::kOk);
  }
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(robot.read(now_s += 0.005, state), HardwareReturn::kOk);
    robot.write(JointCommand{});
  }
  for (int j = 0; j < kJoints; ++j) {
    const DriveState s = state.drive_state[static_cast<std::size_t>(j)];
    EXPECT_TRUE(s == DriveState::kQuickStopActive || s == DriveState::kSwitchOnDisabled)
        << can::cia402::to_string(s);
  }
}

}  // namespace
}  // namespace needle::hal
