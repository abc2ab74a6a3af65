// Drive-side watchdogs on the drive's own clock (sim_host/nodes/drive_node.hpp): a drive that
// follows a torque command and then hears nothing more -- controller dead, or SYNC lost while
// the master sends a disable -- takes its torque off, brakes with the motor and engages its
// holding brake, whether SYNCs come or not. Lockstep: the drive's clock is driven directly
// (on_time); real time: the node host's own poll loop, the master silent.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "firmware/can/bus_layout.hpp"
#include "firmware/common/dimensions.hpp"
#include "hal/robot/robot_interface.hpp"
#include "tests/hal/node_host_thread.hpp"

namespace needle::hal {
namespace {

using can::cia402::DriveState;
constexpr double kTs = kSamplePeriod_s;
constexpr int kJoint = 3;           // A4
constexpr double kTorque_Nm = 5.0;  // moves the decoupled plant's joint noticeably

// Start-up, enable, then 40 cycles with kTorque_Nm on A4: the drive follows it.
double enabled_with_torque(RobotInterface& robot, test::NodeHostThread& nodes) {
  nodes.start();
  EXPECT_EQ(robot.start_up(), HardwareReturn::kOk);
  double now_s = 0.0;
  robot.request_enable(true);
  EXPECT_EQ(robot.run_until_drives(DriveState::kOperationEnabled, now_s), HardwareReturn::kOk);
  JointState state;
  JointCommand command;
  command.torque_Nm[kJoint] = kTorque_Nm;
  for (int k = 0; k < 40; ++k, now_s += kTs) {
    robot.read(now_s, state);
    robot.write(command);
  }
  robot.read(now_s, state);  // this SYNC actuates the last command
  return now_s;
}

RobotInterfaceConfig lockstep_config() {
  RobotInterfaceConfig c;
  c.feedback_timeout_us = 2'000'000;
  return c;
}

void expect_safe(const sim::DriveNode& drive, const char* what) {
  EXPECT_FALSE(drive.state_machine().follows_command()) << what;
  EXPECT_TRUE(drive.state_machine().brake_applied())
      << what << ": " << can::cia402::to_string(drive.state_machine().state());
  EXPECT_EQ(drive.applied_torque_Nm(), 0.0) << what;
}

TEST(HalDriveWatchdog, LockstepControllerDeadTorqueOffAndBrakeOnTheDrivesClock) {
  InProcessBus bus;
  test::NodeHostThread nodes(bus);
  RobotInterface robot(bus.open_port(), lockstep_config());
  enabled_with_torque(robot, nodes);
  nodes.stop();  // the master is silent from now on: no SYNC, no RPDO, no heartbeat
  sim::DriveNode& drive = nodes.host().drive(kJoint);
  ASSERT_TRUE(drive.state_machine().follows_command());
  ASSERT_NEAR(drive.applied_torque_Nm(), kTorque_Nm, 1e-9);
  const double now0 = nodes.host().now_s();
  // Command / SYNC timeout: 50 ms. Within 55 ms the torque is no longer the command's...
  for (double t = 0.0; t <= 0.055; t += 0.001) drive.on_time(now0 + t);
  EXPECT_FALSE(drive.state_machine().follows_command());
  // The motor brakes now: its torque opposes the joint's motion (not the command's +5 Nm).
  EXPECT_LE(drive.applied_torque_Nm() * nodes.plant().read(kJoint).velocity_rad_s, 0.0);
  EXPECT_NE(drive.applied_torque_Nm(), kTorque_Nm);
  // ...and after the braking limit (21 periods) the holding brake is on and the torque off.
  for (double t = 0.055; t <= 0.2; t += 0.001) drive.on_time(now0 + t);
  expect_safe(drive, "controller dead");
}

TEST(HalDriveWatchdog, LockstepSyncLostWhileTheMasterDisablesBrakes) {
  InProcessBus bus;
  test::NodeHostThread nodes(bus);
  RobotInterface robot(bus.open_port(), lockstep_config());
  enabled_with_torque(robot, nodes);
  nodes.stop();
  sim::DriveNode& drive = nodes.host().drive(kJoint);
  ASSERT_TRUE(drive.state_machine().follows_command());
  // The master sends "disable voltage" every period, but its SYNCs are lost.
  const double now0 = nodes.host().now_s();
  const std::uint8_t counter = robot.master().sync_counter();
  for (int k = 1; k <= 40; ++k) {
    can::CanFrame f;
    ASSERT_EQ(
        can::encode(can::DriveTorqueCommand{can::node_of_joint(kJoint),
                                            can::cia402::cw::kCmdDisableVoltage, 0.0, counter},
                    f, robot.master().session_identity()),
        can::CodecStatus::kOk);
    for (int i = 0; i < 5; ++i) drive.on_time(now0 + (k - 1) * kTs + i * 0.001);
    drive.on_frame(f, now0 + k * kTs);
  }
  expect_safe(drive, "SYNC lost");
}

TEST(HalDriveWatchdog, RealTimeControllerDeadTorqueOffAndBrake) {
  InProcessBus bus;
  sim::NodeHostConfig config = test::NodeHostThread::default_config();
  config.clock = sim::ClockMode::kRealTime;
  test::NodeHostThread nodes(bus, config);
  RobotInterfaceConfig rc;
  rc.feedback_timeout_us = 3000;
  RobotInterface robot(bus.open_port(), rc);
  enabled_with_torque(robot, nodes);
  // The controller dies: nothing more on the bus; the node host keeps polling its clock.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  nodes.stop();
  expect_safe(nodes.host().drive(kJoint), "controller dead (real time)");
}

}  // namespace
}  // namespace needle::hal
