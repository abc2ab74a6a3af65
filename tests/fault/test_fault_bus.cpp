// Bus faults closed loop: random frame loss, delayed and duplicated frames, a drive's
// heartbeat lost, an EMCY from a drive, bus-off of the nodes' controller and its recovery, and
// a rogue node on a drive's TPDO1 identifier (spoofing). Each starts at 10 s during insertion.
#include <gtest/gtest.h>

#include "firmware/can/cia402.hpp"
#include "tests/fault/fault_run.hpp"

namespace needle::fault {
namespace {

using control::Mode;
using control::Reason;

// Runs that lose feedback on purpose wait 30 ms (wall) per SYNC for it; the nodes answer in
// ~0.1 ms when they get the CPU.
constexpr std::int64_t kLossyFeedbackTimeout_us = 30000;

sim::FrameFault rule(sim::FaultAction action, double probability, std::uint32_t id = 0,
                     std::uint32_t mask = 0) {
  sim::FrameFault f;
  f.action = action;
  f.direction = sim::FaultDirection::kBoth;
  f.id = id;
  f.mask = mask;
  f.probability = probability;
  f.start_s = kFaultOnset_s;
  return f;
}

void expect_safe_stop(const FaultOutcome& o, Reason reason, std::int64_t max_cycles) {
  ASSERT_TRUE(o.reacted);
  EXPECT_EQ(o.reaction_mode, Mode::kFaultStop);
  EXPECT_EQ(o.reaction_reason, reason) << control::reason_name(o.reaction_reason);
  EXPECT_LE(o.reaction_cycles, max_cycles);
  EXPECT_EQ(o.final_state(), "fault_stop") << "a fault stop must latch";
  EXPECT_EQ(o.stop_cycles_drives_enabled, 0u) << "drives enabled in fault stop";
  EXPECT_EQ(o.hold_cycles_path_advanced, 0u);
  EXPECT_TRUE(o.limits_respected());
}

// Random loss of p of every frame, both directions at the nodes' port, for 3 s from 10 s on.
FaultOutcome frame_loss(double p, FaultCase& c) {
  c.name = "bus frame loss " + std::to_string(static_cast<int>(p * 100)) + " %";
  c.feedback_timeout_us = kLossyFeedbackTimeout_us;
  c.modify = [p](runner::RunSetup& s) {
    sim::FrameFault f = rule(sim::FaultAction::kDrop, p);
    f.end_s = kFaultOnset_s + 3.0;
    s.scenario.frame_faults.push_back(f);
  };
  return run_fault_case(c);
}

// Bounds stated for the loss runs (tip vs truth over the insertion, fault-free 0.23 mm):
// 1 % loss rides through within 3 mm (measured 2.3 mm: one incomplete feedback set in 5 cycles,
// the state predicted meanwhile); at 5 % four incomplete feedback sets in a row are likely (1 -
// 0.95^21 = 66 % of the cycles lack one of the 21 frames) and the supervisor stops safely
// (heartbeat_lost: feedback missing > 3 cycles) rather than act on a predicted state longer.
void expect_bounded_degradation(const FaultOutcome& o, double bound_mm) {
  EXPECT_TRUE(o.limits_respected());
  EXPECT_EQ(o.stop_cycles_drives_enabled, 0u);
  if (o.final_state() == "fault_stop") {
    EXPECT_TRUE(o.final_reason() == "heartbeat_lost" || o.final_reason() == "drive_emergency")
        << o.final_reason();
  } else if (o.final_reason() == "insertion_complete") {
    // Green only within the accuracy: the supervisor holds once the tip leaves its reference
    // by more than 1 mm (tip_error_too_large), so no run completes beyond it.
    EXPECT_LE(o.max_tip_error_mm(), 1.0);
  } else {
    EXPECT_EQ(o.final_reason(), "tip_error_too_large");
  }
  EXPECT_LE(o.max_tip_error_mm_until_stop, bound_mm);
}

TEST(FaultBus, OnePercentFrameLossDegradesBoundedly) {
  FaultCase c;
  c.expected =
      "complete with tip vs truth <= 1 mm, or hold (tip_error_too_large); <= 3 mm until then";
  const FaultOutcome o = frame_loss(0.01, c);
  add_table_row(
      c, o, std::to_string(o.summary["missing_feedback"].get<int>()) + " feedback frames missing");
  expect_bounded_degradation(o, 3.0);
  EXPECT_EQ(o.final_state(), "hold");  // complete within 1 mm, or held (tip error)
}

TEST(FaultBus, FivePercentFrameLossStopsSafelyOrDegradesBoundedly) {
  FaultCase c;
  c.expected = "safe stop on feedback missing > 3 cycles, else tip vs truth <= 3 mm";
  const FaultOutcome o = frame_loss(0.05, c);
  add_table_row(
      c, o, std::to_string(o.summary["missing_feedback"].get<int>()) + " feedback frames missing");
  expect_bounded_degradation(o, 3.0);
}

TEST(FaultBus, DelayedTrackerFramesRideThrough) {
  FaultCase c;
  c.name = "tracker frames delayed 20 ms (30 %)";
  c.expected = "samples used by their time stamps, ride through";
  c.modify = [](runner::RunSetup& s) {
    sim::FrameFault f =
        rule(sim::FaultAction::kDelay, 0.3, 0x090, 0x0FF);  // 0x190, 0x290, 0x390, 0x490
    f.direction = sim::FaultDirection::kSend;
    f.delay_s = 0.020;
    s.scenario.frame_faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o);
  EXPECT_EQ(o.final_reason(), "insertion_complete");
  EXPECT_TRUE(o.limits_respected());
  EXPECT_LE(o.max_tip_error_mm(), 1.0);
}

TEST(FaultBus, DuplicatedFramesAreBenign) {
  FaultCase c;
  c.name = "duplicated frames (5 % of all)";
  c.expected = "identical repeats rejected as stale, no spoofing alarm, ride through";
  c.modify = [](runner::RunSetup& s) {
    sim::FrameFault f = rule(sim::FaultAction::kDuplicate, 0.05);
    f.direction = sim::FaultDirection::kSend;
    s.scenario.frame_faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(
      c, o,
      std::to_string(o.summary["master_rejects"]["stale"].get<int>()) + " stale at the master");
  EXPECT_EQ(o.final_reason(), "insertion_complete");
  EXPECT_GT(o.summary["master_rejects"]["stale"].get<int>() +
                o.summary["tracker_assembler"]["stale"].get<int>(),
            100);
  EXPECT_EQ(o.summary["master_rejects"]["conflicting"].get<int>(), 0);
  EXPECT_EQ(o.summary["tracker_assembler"]["conflicting"].get<int>(), 0);
  EXPECT_TRUE(o.limits_respected());
  EXPECT_LE(o.max_tip_error_mm(), 1.0);
}

TEST(FaultBus, LostDriveHeartbeatStopsWithinItsTimeout) {
  FaultCase c;
  c.name = "drive A3 heartbeat lost";
  // Heartbeat 50 ms, lost after 3 periods: the last one came <= 50 ms before the onset, so the
  // age passes 150 ms at most 150 ms after it: <= 30 cycles, +1 for the decision.
  c.expected = "fault stop (heartbeat_lost) <= 31 cycles";
  c.modify = [](runner::RunSetup& s) {
    s.scenario.frame_faults.push_back(rule(sim::FaultAction::kDrop, 1.0, 0x703, 0x7FF));
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o);
  expect_safe_stop(o, Reason::kHeartbeatLost, 31);
  EXPECT_GE(o.reaction_cycles, 20) << "faster than the heartbeat timeout allows: another cause?";
}

TEST(FaultBus, DriveEmcyStopsAtOnce) {
  FaultCase c;
  c.name = "drive A2 fault + EMCY 0x2310";
  c.expected = "fault stop (drive_emergency) <= 2 cycles";
  c.modify = [](runner::RunSetup& s) {
    sim::TimedFault f = timed_fault(sim::TimedFault::Kind::kDriveFault);
    f.node = 2;
    f.emcy_code = 0x2310;
    s.scenario.timed_faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o);
  expect_safe_stop(o, Reason::kDriveEmergency, 2);
}

// The drive faults (and brakes) but its EMCY is lost: the statusword of the next feedback says
// Fault, and that alone must stop the loop (before, the insertion ran on to its end with the
// arm braked: tip vs truth 71.6 mm).
TEST(FaultBus, DriveFaultWithItsEmcyLostStopsWithinACycle) {
  FaultCase c;
  c.name = "drive A2 fault, its EMCY lost";
  c.expected = "fault stop (drive_fault, from the statusword) <= 2 cycles";
  c.modify = [](runner::RunSetup& s) {
    sim::FrameFault lost = rule(sim::FaultAction::kDrop, 1.0, 0x082, 0x7FF);
    lost.start_s = 0.0;
    s.scenario.frame_faults.push_back(lost);
    sim::TimedFault f = timed_fault(sim::TimedFault::Kind::kDriveFault);
    f.node = 2;
    f.emcy_code = 0x2310;
    s.scenario.timed_faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o);
  expect_safe_stop(o, Reason::kDriveFault, 2);
  EXPECT_LE(o.max_tip_error_mm_until_stop, 1.0);
}

TEST(FaultBus, BusOffOfTheNodesStopsSafelyAndTheBusRecovers) {
  FaultCase c;
  c.name = "bus-off (nodes' controller) 0.5 s, then restart";
  c.feedback_timeout_us = kLossyFeedbackTimeout_us;
  // No feedback: the state is predicted for 3 cycles (max_missing_feedback_cycles), then lost.
  c.expected = "fault stop (heartbeat_lost: no feedback) <= 5 cycles, latched; bus back";
  c.duration_s = 12.0;
  c.modify = [](runner::RunSetup& s) {
    sim::TimedFault f = timed_fault(sim::TimedFault::Kind::kBusOff);
    f.until_s = kFaultOnset_s + 0.5;
    s.scenario.timed_faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o);
  expect_safe_stop(o, Reason::kHeartbeatLost, 5);
  // After the restart the nodes answer again: the missing feedback stops growing. 0.5 s of
  // bus-off is 100 cycles x 14 TPDOs; the master counts only those.
  EXPECT_GE(o.summary["missing_feedback"].get<int>(), 14 * 95);
  EXPECT_LE(o.summary["missing_feedback"].get<int>(), 14 * 102);
}

TEST(FaultBus, RogueNodeOnADriveIdentifierStopsSafely) {
  FaultCase c;
  c.name = "spoofing: rogue TPDO1 on drive A4 (valid CRC and counter)";
  c.expected = "conflicting frames detected, fault stop (rogue_sender) <= 2 cycles";
  c.modify = [](runner::RunSetup& s) {
    sim::TimedFault f = timed_fault(sim::TimedFault::Kind::kSpoofFeedback);
    f.node = 4;
    f.offset_rad = 0.002;  // plausible: 2 mrad, within any range check
    s.scenario.timed_faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o,
                std::to_string(o.summary["master_rejects"]["conflicting"].get<int>()) +
                    " conflicting frames");
  expect_safe_stop(o, Reason::kRogueSender, 2);
  EXPECT_GT(o.summary["master_rejects"]["conflicting"].get<int>(), 0);
}

// A second master on A4's command identifier: well-formed RPDO1s (layout, range, the SYNC's
// counter, "enable operation", +5 Nm) every period, before the master's, but with a CRC
// computed without the session identity. The master sees them on its own identifier; the drive
// refuses them and faults at the second, braked.
TEST(FaultBus, RogueCommandSenderStopsSafelyAndTheDriveBrakes) {
  FaultCase c;
  c.name = "spoofing: rogue RPDO1 on drive A4 (right layout and counter, no identity)";
  c.expected =
      "foreign commands seen, fault stop (rogue_sender) <= 2 cycles; A4 refuses them, faults and "
      "brakes";
  c.modify = [](runner::RunSetup& s) {
    sim::TimedFault f = timed_fault(sim::TimedFault::Kind::kSpoofCommand);
    f.node = 4;
    f.torque_Nm = 5.0;
    s.scenario.timed_faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  const nlohmann::json& a4 = o.summary["drive_nodes"][3];
  add_table_row(c, o,
                std::to_string(a4["unauthenticated_commands"].get<int>()) + " refused at A4, A4 " +
                    a4["state"].get<std::string>());
  expect_safe_stop(o, Reason::kRogueSender, 2);
  EXPECT_GT(o.summary["foreign_commands"].get<int>(), 0);
  EXPECT_GE(a4["unauthenticated_commands"].get<int>(), 2);
  EXPECT_EQ(a4["state"].get<std::string>(),
            can::cia402::to_string(can::cia402::DriveState::kFault));
  EXPECT_TRUE(a4["brake_engaged"].get<bool>());
  EXPECT_EQ(o.summary["drive_nodes"][2]["unauthenticated_commands"].get<int>(), 0)
      << "only A4 was attacked";
}

}  // namespace
}  // namespace needle::fault
