// The fault-injecting port (drop / delay / corrupt / duplicate by probability and schedule,
// silenced node, injected EMCY, bus-off and restart) and the logging ports (candump format,
// joint-state CSV), on an in-process bus.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/codec.hpp"
#include "firmware/robot/dynamics_parameters.hpp"
#include "hal/port/in_process_bus.hpp"
#include "sim_host/sim/candump_log.hpp"
#include "sim_host/sim/fault_injecting_port.hpp"
#include "sim_host/sim/joint_state_csv.hpp"

namespace needle::sim {
namespace {

can::CanFrame frame(std::uint32_t id, std::uint8_t length, std::uint8_t fill = 0x11) {
  can::CanFrame f;
  f.id = id;
  f.length = length;
  for (std::uint8_t i = 0; i < length; ++i) f.data[i] = static_cast<std::uint8_t>(fill + i);
  return f;
}

struct Rig {
  hal::InProcessBus bus{1u << 16};  // room for the statistics runs
  hal::CanPort& inner = bus.open_port();
  hal::CanPort& peer = bus.open_port();
  double now_s = 0.0;
  FaultInjectingPort port{inner, [this] { return now_s; }, 42};

  int drain_peer(std::vector<can::CanFrame>* out = nullptr) {
    int n = 0;
    hal::ReceivedFrame rx;
    while (peer.receive(rx)) {
      ++n;
      if (out) out->push_back(rx.frame);
    }
    return n;
  }
};

TEST(SimFaultPort, PassesEverythingWithoutRules) {
  Rig rig;
  for (int i = 0; i < 10; ++i) EXPECT_EQ(rig.port.send(frame(0x181, 8)), hal::SendResult::kSent);
  EXPECT_EQ(rig.drain_peer(), 10);
  rig.peer.send(frame(0x201, 7));
  hal::ReceivedFrame rx;
  ASSERT_TRUE(rig.port.receive(rx));
  EXPECT_EQ(rx.frame, frame(0x201, 7));
}

TEST(SimFaultPort, DropsByProbabilityOnlyMatchingFramesInsideTheWindow) {
  Rig rig;
  FrameFault drop;
  drop.action = FaultAction::kDrop;
  drop.direction = FaultDirection::kSend;
  drop.id = 0x180;
  drop.mask = 0x780;  // every TPDO1
  drop.probability = 0.25;
  drop.start_s = 1.0;
  drop.end_s = 2.0;
  rig.port.add_rule(drop);
  const int n = 8000;
  for (int i = 0; i < n; ++i) rig.port.send(frame(0x183, 8));
  EXPECT_EQ(rig.drain_peer(), n) << "before the window nothing is lost";
  rig.now_s = 1.5;
  for (int i = 0; i < n; ++i) {
    rig.port.send(frame(0x183, 8));
    rig.port.send(frame(0x283, 8));  // not matched
  }
  std::vector<can::CanFrame> got;
  rig.drain_peer(&got);
  int tpdo1 = 0;
  for (const auto& f : got) tpdo1 += f.id == 0x183;
  const double loss = 1.0 - static_cast<double>(tpdo1) / n;
  EXPECT_NEAR(loss, 0.25, 4.0 * std::sqrt(0.25 * 0.75 / n));
  EXPECT_EQ(static_cast<int>(got.size()) - tpdo1, n);
  EXPECT_EQ(rig.port.fault_counters().dropped, static_cast<std::uint64_t>(n - tpdo1));
  rig.now_s = 2.0;  // end is exclusive
  for (int i = 0; i < 100; ++i) rig.port.send(frame(0x183, 8));
  EXPECT_EQ(rig.drain_peer(), 100);
}

TEST(SimFaultPort, MaxCountLimitsAScheduledFault) {
  Rig rig;
  FrameFault drop;
  drop.id = 0x701;
  drop.mask = 0x7FF;
  drop.max_count = 3;
  const std::size_t rule = rig.port.add_rule(drop);
  for (int i = 0; i < 10; ++i) rig.port.send(frame(0x701, 1));
  EXPECT_EQ(rig.drain_peer(), 7);
  EXPECT_EQ(rig.port.hits(rule), 3u);
}

TEST(SimFaultPort, CorruptedFramesFailTheEndToEndCheck) {
  Rig rig;
  FrameFault corrupt;
  corrupt.action = FaultAction::kCorrupt;
  corrupt.id = can::drive_motion_feedback_id(2);
  corrupt.mask = 0x7FF;
  corrupt.corrupt_byte = 1;
  corrupt.corrupt_xor = 0x80;
  rig.port.add_rule(corrupt);
  can::CanFrame good;
  ASSERT_EQ(can::encode(can::DriveMotionFeedback{2, 0.25, -0.5, 9}, good), can::CodecStatus::kOk);
  rig.port.send(good);
  std::vector<can::CanFrame> got;
  ASSERT_EQ(rig.drain_peer(&got), 1);
  EXPECT_EQ(got[0].data[1], good.data[1] ^ 0x80);
  can::DriveMotionFeedback decoded;
  EXPECT_EQ(can::decode(got[0], decoded), can::CodecStatus::kBadCrc);
}

TEST(SimFaultPort, DuplicatesAndDelaysOnSendAndReceive) {
  Rig rig;
  FrameFault dup;
  dup.action = FaultAction::kDuplicate;
  dup.direction = FaultDirection::kSend;
  dup.id = 0x281;
  dup.mask = 0x7FF;
  rig.port.add_rule(dup);
  FrameFault delay;
  delay.action = FaultAction::kDelay;
  delay.id = 0x181;
  delay.mask = 0x7FF;
  delay.delay_s = 0.012;
  rig.port.add_rule(delay);
  rig.port.send(frame(0x281, 8));
  EXPECT_EQ(rig.drain_peer(), 2);
  rig.port.send(frame(0x181, 8, 0x01));
  rig.port.send(frame(0x182, 8));
  std::vector<can::CanFrame> got;
  rig.drain_peer(&got);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 0x182u) << "the delayed frame is overtaken";
  rig.now_s = 0.010;
  rig.port.flush_due();
  EXPECT_EQ(rig.drain_peer(), 0);
  rig.now_s = 0.012;
  rig.port.flush_due();
  got.clear();
  rig.drain_peer(&got);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], frame(0x181, 8, 0x01));
  // Receive side: a delayed SYNC reaches the nodes later.
  rig.port.clear_rules();
  FrameFault late_sync;
  late_sync.action = FaultAction::kDelay;
  late_sync.direction = FaultDirection::kReceive;
  late_sync.id = 0x080;
  late_sync.mask = 0x7FF;
  late_sync.delay_s = 0.005;
  rig.port.add_rule(late_sync);
  rig.peer.send(frame(0x080, 1));
  hal::ReceivedFrame rx;
  EXPECT_FALSE(rig.port.receive(rx));
  rig.now_s = 0.017;
  EXPECT_TRUE(rig.port.wait_readable(0));
  ASSERT_TRUE(rig.port.receive(rx));
  EXPECT_EQ(rx.frame.id, 0x080u);
  EXPECT_EQ(rig.port.fault_counters().delayed, 2u);
  EXPECT_EQ(rig.port.fault_counters().duplicated, 1u);
}

TEST(SimFaultPort, SilencedNodeSendsNothingButNmtAndSyncPass) {
  Rig rig;
  rig.port.silence_node(3);
  for (std::uint32_t id : {0x083u, 0x183u, 0x283u, 0x583u, 0x703u}) rig.port.send(frame(id, 1));
  rig.port.send(frame(0x184, 8));
  rig.port.send(frame(0x000, 2));
  rig.port.send(frame(0x080, 1));
  std::vector<can::CanFrame> got;
  rig.drain_peer(&got);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].id, 0x184u);
  EXPECT_EQ(rig.port.fault_counters().silenced, 5u);
  rig.port.silence_node(3, false);
  rig.port.send(frame(0x703, 1));
  EXPECT_EQ(rig.drain_peer(), 1);
  EXPECT_THROW(rig.port.silence_node(0), std::invalid_argument);
}

TEST(SimFaultPort, InjectedEmcyDecodes) {
  Rig rig;
  ASSERT_EQ(rig.port.inject_emcy(5, 0x5530, 0x01), hal::SendResult::kSent);
  std::vector<can::CanFrame> got;
  ASSERT_EQ(rig.drain_peer(&got), 1);
  EXPECT_EQ(got[0].id, 0x085u);
  can::EmergencyMessage m;
  ASSERT_EQ(can::decode(got[0], m), can::CodecStatus::kOk);
  EXPECT_EQ(m.node, 5);
  EXPECT_EQ(m.error_code, 0x5530);
  EXPECT_EQ(m.error_register, 0x01);
}

TEST(SimFaultPort, BusOffRefusesSendsUntilRestart) {
  Rig rig;
  rig.port.force_bus_off();
  EXPECT_EQ(rig.port.bus_state(), hal::BusState::kBusOff);
  EXPECT_EQ(rig.port.send(frame(0x181, 8)), hal::SendResult::kBusOff);
  EXPECT_EQ(rig.drain_peer(), 0);
  EXPECT_EQ(rig.port.counters().tx_refused_bus_off, 1u);
  EXPECT_EQ(rig.port.counters().bus_off_events, 1u);
  EXPECT_TRUE(rig.port.restart());
  EXPECT_EQ(rig.port.bus_state(), hal::BusState::kErrorActive);
  EXPECT_EQ(rig.port.send(frame(0x181, 8)), hal::SendResult::kSent);
  EXPECT_EQ(rig.drain_peer(), 1);
  EXPECT_EQ(rig.port.counters().restarts, 1u);
}

TEST(SimFaultPort, RejectsBadRules) {
  Rig rig;
  FrameFault bad;
  bad.probability = 1.5;
  EXPECT_THROW(rig.port.add_rule(bad), std::invalid_argument);
  bad = FrameFault{};
  bad.action = FaultAction::kDelay;
  EXPECT_THROW(rig.port.add_rule(bad), std::invalid_argument) << "a delay needs delay_s";
}

TEST(SimCandumpLog, LinesAreCandumpLFormatAndParseBack) {
  can::CanFrame f = frame(0x181, 8, 0xA0);
  EXPECT_EQ(format_candump_line(1436509052249713, "vcan0", f),
            "(1436509052.249713) vcan0 181#A0A1A2A3A4A5A6A7");
  EXPECT_EQ(format_candump_line(5000, "vcan0", frame(0x080, 0)), "(0000000000.005000) vcan0 080#");
  EXPECT_EQ(format_candump_line(0, "can1", frame(0x7, 2, 0x0F)),
            "(0000000000.000000) can1 007#0F10");
  std::int64_t t = 0;
  std::string iface;
  can::CanFrame back;
  ASSERT_TRUE(parse_candump_line("(1436509052.249713) vcan0 181#A0A1A2A3A4A5A6A7", t, iface, back));
  EXPECT_EQ(t, 1436509052249713);
  EXPECT_EQ(iface, "vcan0");
  EXPECT_EQ(back, f);
  EXPECT_FALSE(parse_candump_line("(1.0) vcan0 181#A0", t, iface, back) && back.length != 1);
  EXPECT_FALSE(parse_candump_line("vcan0 181#A0", t, iface, back));
  EXPECT_FALSE(parse_candump_line("(1.000000) vcan0 181#A", t, iface, back));
  EXPECT_FALSE(parse_candump_line("(1.000000) vcan0 1810#A0", t, iface, back));
}

TEST(SimCandumpLog, PortLogsEveryFrameSentAndReceived) {
  hal::InProcessBus bus;
  hal::CanPort& inner = bus.open_port();
  hal::CanPort& peer = bus.open_port();
  const std::string path =
      (std::filesystem::temp_directory_path() / "needle_sim_candump_test.log").string();
  std::int64_t clock_us = 1000;
  {
    CandumpLogPort log(inner, path, "vcan0", [&] { return clock_us; });
    log.send(frame(0x080, 1, 0x05));
    clock_us = 2500;
    peer.send(frame(0x181, 8));
    hal::ReceivedFrame rx;
    ASSERT_TRUE(log.receive(rx));
    EXPECT_EQ(log.lines(), 2u);
  }
  std::ifstream in(path);
  std::string l1, l2, l3;
  std::getline(in, l1);
  std::getline(in, l2);
  EXPECT_FALSE(std::getline(in, l3));
  EXPECT_EQ(l1, "(0000000000.001000) vcan0 080#05");
  EXPECT_EQ(l2, "(0000000000.002500) vcan0 181#1112131415161718");
  const std::regex candump_l(R"(\(\d{10}\.\d{6}\) \w+ [0-9A-F]{3}#([0-9A-F]{2}){0,8})");
  EXPECT_TRUE(std::regex_match(l1, candump_l));
  EXPECT_TRUE(std::regex_match(l2, candump_l));
  std::filesystem::remove(path);
  EXPECT_THROW(
      CandumpLogPort(inner, "/nonexistent/dir/x.log", "vcan0", [] { return std::int64_t{0}; }),
      std::runtime_error);
}

TEST(SimJointStateCsv, OneRowPerAdvanceWithTheTrueState) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "needle_sim_joints_test.csv").string();
  RigidBodyPlant plant(robot::iiwa7_parameters());
  {
    JointStateCsv csv(path);
    plant.set_step_observer([&](const RigidBodyPlant& p) { csv.write(p); });
    plant.set_brake(6, false);
    plant.apply_torque(6, 0.5);
    plant.advance(0.005);
    plant.advance(0.005);
    EXPECT_EQ(csv.rows(), 2u);
  }
  std::ifstream in(path);
  std::string header, row1, row2;
  std::getline(in, header);
  std::getline(in, row1);
  std::getline(in, row2);
  EXPECT_EQ(header.rfind("t_s,q1_rad,", 0), 0u);
  EXPECT_NE(header.find("qd7_rad_s,tau1_Nm"), std::string::npos);
  EXPECT_NE(header.find("tau_link7_Nm,brakes"), std::string::npos);
  std::vector<double> values;
  std::stringstream s(row2);
  std::string cell;
  while (std::getline(s, cell, ',')) values.push_back(std::stod(cell));
  ASSERT_EQ(values.size(), 1u + 4u * kJoints + 1u);
  EXPECT_DOUBLE_EQ(values[0], 0.01);
  EXPECT_DOUBLE_EQ(values[7], plant.state().q_rad(6));
  EXPECT_DOUBLE_EQ(values[14], plant.state().qd_rad_s(6));
  EXPECT_DOUBLE_EQ(values[21], 0.5);
  EXPECT_EQ(values[29], 63.0) << "joints 1..6 braked";
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace needle::sim
