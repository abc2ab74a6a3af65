// Tracker faults closed loop: dropouts, occlusions of 0.3 s / 1 s / 5 s, outliers,
// a marker swap, a frozen stream and time stamps going backwards, each started at 10 s during
// the insertion. The GP must ride through short gaps with growing uncertainty; the supervisor
// must hold (path still) when the data age or the innovation says the prediction is not to be
// trusted and resume when valid data return; outliers must never enter the GP window.
#include <gtest/gtest.h>

#include <cmath>

#include "firmware/gp/pose_coordinates.hpp"
#include "tests/fault/fault_run.hpp"

namespace needle::fault {
namespace {

using control::Mode;
using control::Reason;

// Stale tracking: the supervisor's threshold of the runs (run_setup.cpp) in cycles.
std::uint32_t stale_cycles() {
  runner::RunSetup s;
  make_fault_setup(s);
  return s.controller.supervisor.tracking_stale_cycles;
}

void expect_completes(const FaultOutcome& o) {
  EXPECT_EQ(o.final_state(), "hold");
  EXPECT_EQ(o.final_reason(), "insertion_complete");
  EXPECT_TRUE(o.limits_respected());
  EXPECT_EQ(o.hold_cycles_path_advanced, 0u) << "the needle advanced while holding";
  EXPECT_EQ(o.accounting.received, o.accounting.used + o.accounting.rejected())
      << "a tracker sample is unaccounted for";
}

TEST(FaultTracker, TwentyPercentDropoutsRideThrough) {
  FaultCase c;
  c.name = "tracker dropouts 20 %";
  c.expected = "ride through, no hold";
  c.modify = [](runner::RunSetup& s) {
    // The header frame of a sample lost: the sample is incomplete, 20 % of the samples from 10 s.
    sim::FrameFault f;
    f.action = sim::FaultAction::kDrop;
    f.direction = sim::FaultDirection::kSend;
    f.id = 0x190;
    f.mask = 0x7FF;
    f.probability = 0.2;
    f.start_s = kFaultOnset_s;
    s.scenario.frame_faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o);
  expect_completes(o);
  EXPECT_FALSE(o.reacted) << "held on 20 % dropouts";
  EXPECT_LE(o.max_tip_error_mm(), 1.0);
}

FaultOutcome occlusion(double duration_s, const std::string& expected, FaultCase& c) {
  c.name = "occlusion " + std::to_string(duration_s).substr(0, 3) + " s";
  c.expected = expected;
  c.end_s = kFaultOnset_s + duration_s;
  c.duration_s = 16.0 + duration_s;
  c.modify = [duration_s](runner::RunSetup& s) {
    s.scenario.tracker.occlusions = {{kFaultOnset_s, duration_s}};
  };
  return run_fault_case(c);
}

TEST(FaultTracker, ShortOcclusionIsBridgedWithGrowingUncertainty) {
  FaultCase c;
  const FaultOutcome o = occlusion(0.3, "ride through on the prediction, std grows", c);
  add_table_row(c, o);
  expect_completes(o);
  EXPECT_FALSE(o.reacted) << "held on a 0.3 s occlusion";
  // The uncertainty grew during the gap: above its value before the onset.
  double std_before = 0.0;
  for (const CycleRecord& r : o.cycles)
    if (r.t_s > kFaultOnset_s - 0.5 && r.t_s < kFaultOnset_s)
      std_before = std::fmax(std_before, r.prediction_std_mm);
  EXPECT_GT(o.max_prediction_std_mm, 1.5 * std_before);
  EXPECT_LE(o.max_tip_error_mm(), 1.0);
}

void expect_hold_then_resume(const FaultCase& c, const FaultOutcome& o,
                             std::int64_t max_reaction_cycles) {
  ASSERT_TRUE(o.reacted);
  EXPECT_EQ(o.reaction_mode, Mode::kHold);
  EXPECT_LE(o.reaction_cycles, max_reaction_cycles);
  EXPECT_TRUE(o.resumed) << "did not resume after valid data returned";
  if (c.end_s > 0.0) {
    EXPECT_GE(o.resume_t_s, c.end_s) << "resumed before the cause had gone";
  }
  expect_completes(o);
}

TEST(FaultTracker, OneSecondOcclusionHoldsOnStaleDataAndResumes) {
  FaultCase c;
  const FaultOutcome o = occlusion(1.0, "hold (stale / uncertain) within 0.5 s, resume", c);
  add_table_row(c, o);
  expect_hold_then_resume(c, o, stale_cycles() + 2);
}

TEST(FaultTracker, FiveSecondOcclusionHoldsAndResumes) {
  FaultCase c;
  const FaultOutcome o = occlusion(5.0, "hold within 0.5 s, resume (no retract: < 10 s)", c);
  add_table_row(c, o);
  expect_hold_then_resume(c, o, stale_cycles() + 2);
}

TEST(FaultTracker, OutliersNeverEnterTheWindow) {
  FaultCase c;
  c.name = "outliers 5 mm, 20 % of samples for 3 s";
  c.expected = "rejected by the innovation gate, none in the GP window";
  c.modify = [](runner::RunSetup& s) {
    sim::TrackerFault f = tracker_fault(sim::TrackerFault::Kind::kOutlier);
    f.duration_s = 3.0;
    f.magnitude_mm = 5.0;
    f.probability = 0.2;
    s.scenario.tracker.faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o,
                std::to_string(o.accounting.rejected_outlier) + " of " +
                    std::to_string(o.summary["tracker_outliers_sent"].get<int>()) +
                    " outliers gated; worst window sample vs truth " +
                    std::to_string(o.worst_window_error_mm).substr(0, 5) + " mm");
  EXPECT_GT(o.window_checks, 100u);
  // Tracker noise is 0.1 mm per axis: 1 mm is 10 sigma, a 5 mm spike is far beyond.
  EXPECT_LT(o.worst_window_error_mm, 1.0) << "an outlier entered the GP window";
  // Every outlier sent was gated, and nothing else (the simulator counts the spikes it added).
  EXPECT_GT(o.summary["tracker_outliers_sent"].get<int>(), 10);
  EXPECT_EQ(o.accounting.rejected_outlier, o.summary["tracker_outliers_sent"].get<std::uint64_t>());
  expect_completes(o);
  EXPECT_LE(o.max_tip_error_mm(), 1.0);
}

TEST(FaultTracker, MarkerSwapHoldsAndResumes) {
  FaultCase c;
  c.name = "marker swap: 20 mm offset for 2 s";
  c.expected = "hold (prediction untrusted), needle still, resume";
  c.end_s = kFaultOnset_s + 2.0;
  c.duration_s = 18.0;
  c.modify = [](runner::RunSetup& s) {
    sim::TrackerFault f = tracker_fault(sim::TrackerFault::Kind::kOffset);
    f.duration_s = 2.0;
    f.magnitude_mm = 20.0;
    f.direction = {0.0, 1.0, 0.0};
    s.scenario.tracker.faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o);
  // Three suspect samples at 60 Hz (plus latency and a dropout): well within 20 cycles.
  expect_hold_then_resume(c, o, 20);
  EXPECT_EQ(o.reaction_reason, Reason::kPredictionUntrusted);
  // The swapped marker never entered the window, so the needle never followed it; holding, the
  // needle stops following the breathing: the tip-vs-truth error is then up to the breathing
  // amplitude (10 mm cranio-caudal), never the 20 mm offset.
  EXPECT_LT(o.worst_window_error_mm, 1.0) << "the swapped marker entered the GP window";
  EXPECT_LE(o.max_tip_error_mm(), 11.0);
}

TEST(FaultTracker, FrozenStreamIsDetectedAndHolds) {
  FaultCase c;
  c.name = "frozen stream 1 s (same sequence repeated)";
  c.expected = "repeats rejected as stale, hold on data age, resume";
  c.end_s = kFaultOnset_s + 1.0;
  c.duration_s = 17.0;
  c.modify = [](runner::RunSetup& s) {
    sim::TrackerFault f = tracker_fault(sim::TrackerFault::Kind::kFrozen);
    f.duration_s = 1.0;
    s.scenario.tracker.faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o);
  expect_hold_then_resume(c, o, stale_cycles() + 2);
  EXPECT_EQ(o.reaction_reason, Reason::kTrackingStale);
}

TEST(FaultTracker, TimeStampsGoingBackwardsAreRejected) {
  FaultCase c;
  c.name = "time stamps 0.5 s backwards for 0.4 s";
  c.expected = "samples rejected (not increasing), ride through";
  c.modify = [](runner::RunSetup& s) {
    sim::TrackerFault f = tracker_fault(sim::TrackerFault::Kind::kTimeBackwards);
    f.duration_s = 0.4;
    f.time_step_s = 0.5;
    s.scenario.tracker.faults.push_back(f);
  };
  const FaultOutcome o = run_fault_case(c);
  add_table_row(c, o);
  expect_completes(o);
  // 24 samples stamped in the window at 60 Hz, minus the 3 % dropouts: all rejected by the
  // assembler (stamp not after the last delivered one), so the controller never sees them.
  EXPECT_GE(o.summary["tracker_assembler"]["timestamp_not_increasing"].get<int>(), 18);
  EXPECT_LE(o.summary["tracker_assembler"]["timestamp_not_increasing"].get<int>(), 24);
  EXPECT_EQ(o.accounting.rejected_not_increasing, 0u);
  EXPECT_LE(o.max_tip_error_mm(), 1.0);
}

}  // namespace
}  // namespace needle::fault
