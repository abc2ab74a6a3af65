#pragma once
// The master (RobotInterface) and the simulated nodes (NodeHostThread) on one in-process bus:
// the rig of the HAL's fault tests, which add how one period runs.
#include <gtest/gtest.h>

#include "hal/robot/robot_interface.hpp"
#include "tests/hal/node_host_thread.hpp"

namespace needle::test {

struct RobotRig {
  hal::InProcessBus bus;
  NodeHostThread nodes{bus};
  hal::CanPort& port = bus.open_port();
  hal::RobotInterface robot{port, config()};
  double now_s = 0.0;
  hal::JointState state;
  hal::JointCommand command;

  static hal::RobotInterfaceConfig config() {
    hal::RobotInterfaceConfig c;
    c.feedback_timeout_us = 200'000;  // short: some cycles of the tests lose feedback on purpose
    return c;
  }
  // Starts the nodes, brings the master up and every drive to Operation enabled.
  void enable() {
    nodes.start();
    ASSERT_EQ(robot.start_up(), hal::HardwareReturn::kOk);
    robot.request_enable(true);
    ASSERT_EQ(robot.run_until_drives(can::cia402::DriveState::kOperationEnabled, now_s),
              hal::HardwareReturn::kOk);
  }
};

}  // namespace needle::test
