// Lockstep integration on a real vcan0 (through with_vcan0.sh: native or User-Mode Linux):
// the simulated nodes run as their own process (needle_sim_nodes), vcan_capture records the bus
// (tests/hal/vcan/vcan_capture.cpp: lossless, or it says how many frames its socket dropped),
// the RobotInterface does the full start-up and 2000 SYNC cycles (10 s simulated). Then: zero
// lost, rejected or unexpected frames on either side, zero frames dropped by the capture; every
// frame of the capture is decoded by the DBC and agrees with the codec; the exact bus load of the
// capture is reported.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/codec.hpp"
#include "firmware/can/e2e.hpp"
#include "hal/robot/robot_interface.hpp"
#include "hal/socketcan/socketcan_port.hpp"
#include "tests/hal/dbc_parser.hpp"
#include "tests/support/can_bus_load.hpp"

extern char** environ;

namespace needle::hal {
namespace {

using can::cia402::DriveState;

struct Child {
  pid_t pid = -1;
  static Child spawn(const std::vector<std::string>& argv, const std::string& stdout_path,
                     bool stderr_too = false) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    if (stderr_too) posix_spawn_file_actions_adddup2(&actions, 1, 2);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    Child c;
    if (posix_spawnp(&c.pid, args[0], &actions, nullptr, args.data(), environ) != 0) c.pid = -1;
    posix_spawn_file_actions_destroy(&actions);
    return c;
  }
  int stop(int sig) {
    if (pid <= 0) return -1;
    kill(pid, sig);
    int status = 0;
    waitpid(pid, &status, 0);
    pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
};

// vcan_capture creates its output file once its socket is bound.
bool wait_for_file(const std::string& path, double max_s) {
  for (double waited = 0; waited < max_s; waited += 0.05) {
    if (access(path.c_str(), F_OK) == 0) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The capture goes to a RAM file system: inside User-Mode Linux the host file system (hostfs)
// is slow.
std::string temp_path(const char* name) {
  const char* dir = std::getenv("NEEDLE_VCAN_ARTIFACTS");
  const std::string base = dir ? dir : (access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp");
  return base + "/needle_vcan_" + std::to_string(getpid()) + "_" + name;
}

TEST(HalVcanLockstep, TwoThousandCyclesCleanAndEveryFrameDecodedByTheDbc) {
  const std::string capture = temp_path("candump.log");
  const std::string nodes_out = temp_path("nodes.txt");
  const std::string capture_report = temp_path("capture.txt");
  std::remove(capture.c_str());
  // Its 64 MiB receive buffer holds the whole run, should it be descheduled for a while.
  Child recorder =
      Child::spawn({NEEDLE_VCAN_CAPTURE, "vcan0", capture}, capture_report, /*stderr too*/ true);
  ASSERT_GT(recorder.pid, 0);
  ASSERT_TRUE(wait_for_file(capture, 30.0))
      << "vcan_capture did not start: " << read_file(capture_report);
  Child nodes = Child::spawn(
      {NEEDLE_SIM_NODES, "--interface", "vcan0", "--clock", "lockstep", "--idle-exit-s", "30"},
      nodes_out);
  ASSERT_GT(nodes.pid, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // both sockets bound

  SocketCanOptions options;
  options.interface = "vcan0";
  options.filters = needle_master_filters();
  std::string error;
  auto port = SocketCanPort::open(options, &error);
  ASSERT_NE(port, nullptr) << error;
  RobotInterfaceConfig config;
  config.feedback_timeout_us = 5'000'000;  // lockstep: wait for the nodes however slow the machine
  RobotInterface robot(*port, config);
  ASSERT_EQ(robot.start_up(), HardwareReturn::kOk);
  double now_s = 0.0;
  robot.request_enable(true);
  ASSERT_EQ(robot.run_until_drives(DriveState::kOperationEnabled, now_s), HardwareReturn::kOk);

  JointState state;
  JointCommand command;
  int tracker_samples = 0;
  const int cycles = 2000;
  for (int k = 0; k < cycles; ++k, now_s += 0.005) {
    ASSERT_EQ(robot.read(now_s, state), HardwareReturn::kOk) << "cycle " << k;
    can::TrackerSample sample;
    while (robot.next_tracker_sample(sample)) ++tracker_samples;
    command.torque_Nm[0] = 0.02 * std::sin(2 * M_PI * k / 400.0);  // A1 moves to and fro
    ASSERT_EQ(robot.write(command), HardwareReturn::kOk);
  }
  ASSERT_EQ(robot.shut_down(now_s), HardwareReturn::kOk);
  const RobotHealth health = robot.health();
  const std::uint32_t identity = robot.master().session_identity();
  EXPECT_EQ(nodes.stop(SIGTERM), 0);
  // Every frame is in the recorder's socket queue by now; on SIGINT it reads them all, then exits.
  const int recorder_exit = recorder.stop(SIGINT);
  const std::string recorder_report = read_file(capture_report);
  std::printf("%s", recorder_report.c_str());
  EXPECT_EQ(recorder_exit, 0) << "the capture is not lossless: " << recorder_report;
  EXPECT_NE(recorder_report.find(" 0 dropped"), std::string::npos) << recorder_report;

  // ---- master side ----
  EXPECT_EQ(health.master.rejects.total(), 0u);
  EXPECT_EQ(health.master.unexpected, 0u);
  EXPECT_EQ(health.master.missing_feedback, 0u);
  EXPECT_EQ(health.master.sdo_timeouts, 0u);
  EXPECT_EQ(health.master.tx_failures, 0u);
  EXPECT_EQ(health.port.rx_dropped, 0u);
  EXPECT_EQ(health.port.tx_would_block + health.port.tx_no_buffers + health.port.tx_errors, 0u);
  EXPECT_EQ(health.tracker.incomplete + health.tracker.rejects.total(), 0u);
  EXPECT_TRUE(health.all_nodes_alive);
  EXPECT_NEAR(tracker_samples, cycles * 0.005 * 60.0, 3.0);

  // ---- node side (its closing line) ----
  const std::string nodes_report = read_file(nodes_out);
  EXPECT_NE(nodes_report.find("unexpected=0 rejected=0 missed_commands=0"), std::string::npos)
      << nodes_report;

  // ---- the capture, decoded by the DBC ----
  const test::DbcFile dbc = test::parse_dbc_file(NEEDLE_DBC_PATH);
  ASSERT_TRUE(dbc.errors.empty());
  std::ifstream in(capture);
  ASSERT_TRUE(in) << capture;
  std::string line;
  std::map<can::MessageKind, int> by_kind;
  int frames = 0, undecodable = 0, codec_rejects = 0, mismatches = 0;
  double bits = 0.0;
  while (std::getline(in, line)) {
    double t = 0;
    std::string iface;
    can::CanFrame f;
    if (!test::parse_candump_line(line, t, iface, f)) {
      ++undecodable;
      ADD_FAILURE() << "not a classic CAN log line: " << line;
      continue;
    }
    ++frames;
    bits += can::frame_bits_exact(f);
    const can::MessageKind kind = can::classify(f.id).kind;
    ++by_kind[kind];
    const auto values = test::dbc_decode(dbc, f);
    if (!values) {
      ++undecodable;
      ADD_FAILURE() << "DBC cannot decode " << line;
      continue;
    }
    // The codec must accept the same frame, and agree with the DBC on the physical values.
    if (kind == can::MessageKind::kDriveMotionFeedback) {
      can::DriveMotionFeedback m;
      if (can::decode(f, m) != can::CodecStatus::kOk)
        ++codec_rejects;
      else if (std::fabs(values->at("Position") - m.position_rad) > 1e-12 ||
               std::fabs(values->at("Velocity") - m.velocity_rad_s) > 1e-12)
        ++mismatches;
    } else if (kind == can::MessageKind::kDriveTorqueCommand) {
      can::DriveTorqueCommand m;  // keyed by the master's session identity
      if (can::decode(f, m, identity) != can::CodecStatus::kOk)
        ++codec_rejects;
      else if (std::fabs(values->at("TargetTorque") - m.target_torque_Nm) > 1e-12)
        ++mismatches;
    } else if (kind >= can::MessageKind::kDriveTorqueCommand &&
               kind <= can::MessageKind::kTrackerQuaternionXyz) {
      if (!can::e2e::check(f, kind == can::MessageKind::kDrivePositionCommand ? identity : 0))
        ++codec_rejects;
    }
  }
  EXPECT_EQ(undecodable, 0);
  EXPECT_EQ(codec_rejects, 0);
  EXPECT_EQ(mismatches, 0);
  // Every SYNC answered by 7 x TPDO1, 7 x TPDO2 and 7 x RPDO1: nothing lost on the way.
  const int syncs = by_kind[can::MessageKind::kSync];
  EXPECT_GE(syncs, cycles);
  EXPECT_EQ(by_kind[can::MessageKind::kDriveMotionFeedback], 7 * syncs);
  EXPECT_EQ(by_kind[can::MessageKind::kDriveStatusFeedback], 7 * syncs);
  EXPECT_EQ(by_kind[can::MessageKind::kDriveTorqueCommand], 7 * syncs);
  EXPECT_EQ(by_kind[can::MessageKind::kUnknown], 0);
  // Bus load of the capture: its exact wire bits over the simulated time it spans.
  const double simulated_s = syncs * 0.005;
  const double load = bits / simulated_s / 1e6;
  std::printf("capture: %d frames, %d SYNC, %.1f s simulated; exact bus load at 1 Mbit/s %.1f %%\n",
              frames, syncs, simulated_s, 100.0 * load);
  RecordProperty("bus_load_percent", std::to_string(100.0 * load));
  EXPECT_LT(load, 0.60);
  if (!HasFailure() && std::getenv("NEEDLE_KEEP_CAPTURE") == nullptr) {
    std::remove(capture.c_str());
    std::remove(nodes_out.c_str());
    std::remove(capture_report.c_str());
  }
}

}  // namespace
}  // namespace needle::hal
