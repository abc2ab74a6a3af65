// Controller faults closed loop: the MPC hitting its iteration cap (injected through
// Controller::inject_mpc_iteration_cap), a reference beyond the joint limits (the planned path
// displaced mid-insertion), and a cough (the target moves 15 mm in 0.3 s). Limits must never be
// violated; the supervisor's state and reason are logged (transitions in the summary).
#include <gtest/gtest.h>

#include "tests/fault/fault_run.hpp"

namespace needle::fault {
namespace {

using control::Mode;
using control::Reason;

TEST(FaultController, MpcIterationCapHoldsAndResumes) {
  FaultCase c;
  c.name = "MPC iteration cap, 60 cycles";
  c.expected = "hold (mpc_iteration_cap) after 5 strikes, resume";
  c.end_s = kFaultOnset_s + 0.3;
  c.duration_s = 17.0;
  bool injected = false;
  c.on_cycle = [&](control::Controller& ctl, const control::Telemetry&,
                   const runner::CycleContext& ctx) {
    if (!injected && ctx.truth_t_s + 1e-9 >= kFaultOnset_s) {
      ctl.inject_mpc_iteration_cap(60);
      injected = true;
    }
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o);
  ASSERT_TRUE(o.reacted);
  EXPECT_EQ(o.reaction_mode, Mode::kHold);
  EXPECT_EQ(o.reaction_reason, Reason::kMpcIterationCap);
  // The injection acts from the next step: 5 strikes = cycles 1..5 after it.
  EXPECT_LE(o.reaction_cycles, 6);
  EXPECT_GE(o.reaction_cycles, 5);
  EXPECT_TRUE(o.resumed);
  EXPECT_GE(o.resume_t_s, c.end_s);
  EXPECT_EQ(o.final_reason(), "insertion_complete");
  EXPECT_EQ(o.hold_cycles_path_advanced, 0u);
  EXPECT_TRUE(o.limits_respected());
}

TEST(FaultController, ReferenceBeyondJointLimitsHoldsAndNeverViolatesThem) {
  FaultCase c;
  c.name = "reference beyond joint limits (path +0.5 m)";
  c.expected =
      "hold (reference_unreachable) once in the horizon, no resume (retract after 10 s); limits "
      "never violated";
  c.onset_s = 9.0;  // before the displaced samples enter the horizon (~9.8 s)
  std::size_t from = 0;
  c.modify = [&from](runner::RunSetup& s) {
    // From 1 s into the insertion on, the planned tip is 0.5 m further along base x: beyond the
    // 0.8 m reach, reachable only by leaving the joint limits.
    from = s.insertion_start_index + 200;
    for (std::size_t i = from; i < s.path.samples.size(); ++i)
      s.path.samples[i].tool_position_m.x() += 0.5;
  };
  const FaultOutcome o = run_fault_case(c);
  // Reaction counted from the first cycle whose horizon holds a displaced sample.
  std::int64_t entered = -1, reaction = -1;
  for (std::size_t i = 0; i < o.cycles.size(); ++i) {
    if (entered < 0 && o.cycles[i].path_index + kHorizonPoints - 1 >= from)
      entered = static_cast<std::int64_t>(i);
    if (entered >= 0 && reaction < 0 && o.cycles[i].mode == Mode::kHold)
      reaction = static_cast<std::int64_t>(i) - entered;
  }
  add_table_row(
      c, o,
      "hold " + std::to_string(reaction) + " cycles after the displaced path entered the horizon");
  ASSERT_TRUE(o.reacted);
  EXPECT_EQ(o.reaction_mode, Mode::kHold);
  EXPECT_EQ(o.reaction_reason, Reason::kReferenceUnreachable);
  EXPECT_GE(reaction, 0);
  EXPECT_LE(reaction, 2);
  EXPECT_EQ(o.hold_cycles_path_advanced, 0u) << "the needle advanced toward an unreachable path";
  EXPECT_TRUE(o.limits_respected());
  EXPECT_FALSE(o.resumed) << "resumed toward an unreachable path";
  EXPECT_EQ(o.final_reason(), "reference_unreachable");
}

TEST(FaultController, CoughHoldsWithinLimits) {
  FaultCase c;
  c.name = "cough: target 15 mm in 0.3 s, back after 0.5 s";
  c.expected = "hold (prediction untrusted), limits respected, resume";
  c.duration_s = 18.0;
  c.end_s = kFaultOnset_s + 0.8;
  c.modify = [](runner::RunSetup& s) {
    sim::TrackerFault f = tracker_fault(sim::TrackerFault::Kind::kCough);
    f.duration_s = 0.5;
    f.rise_s = 0.3;
    f.magnitude_mm = 15.0;
    f.direction = {0.3, 0.0, 1.0};
    s.scenario.tracker.faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o, "tip error includes the cough itself");
  ASSERT_TRUE(o.reacted);
  EXPECT_EQ(o.reaction_mode, Mode::kHold);
  EXPECT_TRUE(o.resumed);
  EXPECT_EQ(o.final_reason(), "insertion_complete");
  EXPECT_EQ(o.hold_cycles_path_advanced, 0u);
  EXPECT_TRUE(o.limits_respected());
}

}  // namespace
}  // namespace needle::fault
