// Supervisor state machine: transitions, reaction times in cycles, latching, log.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>

#include "firmware/control/supervisor.hpp"
#include "firmware/control/untrusted_values.hpp"

namespace needle::control {
namespace {

SupervisorInputs ready_inputs() {
  SupervisorInputs in;
  in.drives_enabled = true;
  in.gp_window_filled = true;
  return in;
}

// Runs the supervisor to the insertion phase.
Supervisor in_insertion(const SupervisorConfig& config = SupervisorConfig{}) {
  Supervisor s(config);
  SupervisorInputs in = ready_inputs();
  s.step(in);
  in.approach_done = true;
  s.step(in);
  EXPECT_EQ(s.mode(), Mode::kInsertion);
  return s;
}

TEST(Supervisor, StartupWaitsForDrivesTrackingAndWindow) {
  Supervisor s;
  SupervisorInputs in;
  for (int i = 0; i < 10; ++i) {
    const SupervisorOutputs out = s.step(in);
    EXPECT_EQ(out.mode, Mode::kStartup);
    EXPECT_FALSE(out.advance_path);
    EXPECT_FALSE(out.follow_prediction);
  }
  in.drives_enabled = true;
  EXPECT_EQ(s.step(in).mode, Mode::kStartup);  // GP window not filled yet
  in.gp_window_filled = true;
  in.tracking_age_cycles = 1000;  // tracking stale: still not ready
  EXPECT_EQ(s.step(in).mode, Mode::kStartup);
  in.tracking_age_cycles = 0;
  EXPECT_EQ(s.step(in).mode, Mode::kApproach);
  ASSERT_EQ(s.log().size(), 1);
  EXPECT_EQ(s.log().at(0).reason, Reason::kReady);
}

TEST(Supervisor, NominalSequenceEndsInHoldFollowingTheTarget) {
  Supervisor s = in_insertion();
  SupervisorInputs in = ready_inputs();
  SupervisorOutputs out = s.step(in);
  EXPECT_TRUE(out.advance_path);
  EXPECT_TRUE(out.follow_prediction);
  in.insertion_done = true;
  out = s.step(in);
  EXPECT_EQ(out.mode, Mode::kHold);
  EXPECT_EQ(s.hold_reason(), Reason::kInsertionComplete);
  EXPECT_FALSE(out.advance_path);
  EXPECT_TRUE(out.follow_prediction);
  // A planned hold never times out into a retract.
  for (int i = 0; i < 5000; ++i) out = s.step(in);
  EXPECT_EQ(out.mode, Mode::kHold);
}

TEST(Supervisor, StaleTrackingHoldsStillAndResumesAfterTrustedData) {
  const SupervisorConfig config;
  Supervisor s = in_insertion(config);
  SupervisorInputs in = ready_inputs();
  std::uint32_t cycles_to_hold = 0;
  for (std::uint32_t age = 1; age < 100; ++age) {
    in.tracking_age_cycles = age;
    const SupervisorOutputs out = s.step(in);
    if (out.mode == Mode::kHold) {
      cycles_to_hold = age;
      EXPECT_FALSE(out.advance_path);
      EXPECT_FALSE(out.follow_prediction);  // needle still
      break;
    }
  }
  EXPECT_EQ(cycles_to_hold, config.tracking_stale_cycles + 1);
  EXPECT_EQ(s.hold_reason(), Reason::kTrackingStale);

  in.tracking_age_cycles = 0;
  std::uint32_t cycles_to_resume = 0;
  for (std::uint32_t i = 1; i < 200; ++i) {
    const SupervisorOutputs out = s.step(in);
    if (out.mode == Mode::kInsertion) {
      cycles_to_resume = i;
      break;
    }
    EXPECT_FALSE(out.follow_prediction);
  }
  EXPECT_EQ(cycles_to_resume, config.resume_cycles);
  EXPECT_EQ(s.log().at(s.log().size() - 1).reason, Reason::kTrustRestored);
}

TEST(Supervisor, SingleOutliersDoNotHoldConsecutiveOnesDo) {
  const SupervisorConfig config;
  Supervisor s = in_insertion(config);
  SupervisorInputs in = ready_inputs();
  in.new_tracker_sample = true;
  for (int i = 0; i < 20; ++i) {
    in.innovation = (i % 2 == 0) ? 10.0 : 0.5;  // alternating outliers
    EXPECT_EQ(s.step(in).mode, Mode::kInsertion);
  }
  in.innovation = -10.0;
  for (std::uint32_t i = 1; i < config.innovation_strikes; ++i)
    EXPECT_EQ(s.step(in).mode, Mode::kInsertion);
  EXPECT_EQ(s.step(in).mode, Mode::kHold);
  EXPECT_EQ(s.hold_reason(), Reason::kPredictionUntrusted);
}

TEST(Supervisor, FaultsStopAndLatch) {
  const Reason expected[] = {Reason::kHeartbeatLost, Reason::kDriveEmergency, Reason::kBusOff,
                             Reason::kJointLimit,    Reason::kNonFiniteData,  Reason::kRogueSender};
  for (const Reason reason : expected) {
    Supervisor s = in_insertion();
    SupervisorInputs in = ready_inputs();
    in.heartbeat_lost = reason == Reason::kHeartbeatLost;
    in.drive_emergency = reason == Reason::kDriveEmergency;
    in.bus_off = reason == Reason::kBusOff;
    in.rogue_sender = reason == Reason::kRogueSender;
    in.joint_limit_violated = reason == Reason::kJointLimit;
    in.non_finite_data = reason == Reason::kNonFiniteData;
    SupervisorOutputs out = s.step(in);
    EXPECT_EQ(out.mode, Mode::kFaultStop) << reason_name(reason);
    EXPECT_FALSE(out.drives_enabled);
    EXPECT_EQ(s.hold_reason(), reason);
    out = s.step(ready_inputs());  // the cause has gone: still stopped
    EXPECT_EQ(out.mode, Mode::kFaultStop);
    EXPECT_FALSE(out.advance_path);
  }
}

TEST(Supervisor, UnplannedHoldTooLongRetractsThenHolds) {
  SupervisorConfig config;
  config.max_hold_cycles = 50;
  Supervisor s = in_insertion(config);
  SupervisorInputs in = ready_inputs();
  in.tracking_age_cycles = 1000;
  int cycles = 0;
  while (s.mode() != Mode::kRetract && cycles < 1000) {
    s.step(in);
    ++cycles;
  }
  ASSERT_EQ(s.mode(), Mode::kRetract);
  EXPECT_EQ(cycles, 1 + 51);  // one cycle to hold, then max_hold_cycles + 1
  const SupervisorOutputs out = s.step(in);
  EXPECT_TRUE(out.reverse_path);
  EXPECT_FALSE(out.follow_prediction);
  in.retract_done = true;
  EXPECT_EQ(s.step(in).mode, Mode::kHold);
  EXPECT_EQ(s.hold_reason(), Reason::kRetractDone);
}

TEST(Supervisor, RepeatedIterationCapsHold) {
  const SupervisorConfig config;
  Supervisor s = in_insertion(config);
  SupervisorInputs in = ready_inputs();
  in.mpc_iteration_cap = true;
  for (std::uint32_t i = 1; i < config.mpc_cap_strikes; ++i)
    EXPECT_EQ(s.step(in).mode, Mode::kInsertion);
  EXPECT_EQ(s.step(in).mode, Mode::kHold);
  EXPECT_EQ(s.hold_reason(), Reason::kMpcIterationCap);
  // Holding on a solver cap keeps following the (trusted) prediction.
  EXPECT_TRUE(s.step(in).follow_prediction);
}

TEST(Supervisor, FastGradientSolutionOutsideTheStateRowsHoldsAtOnceAndResumes) {
  const SupervisorConfig config;
  Supervisor s = in_insertion(config);
  SupervisorInputs in = ready_inputs();
  in.mpc_state_rows_violated = true;
  EXPECT_EQ(s.step(in).mode, Mode::kHold)
      << "no strikes: the command does not meet the joint limits' rows";
  EXPECT_EQ(s.hold_reason(), Reason::kMpcStateRowsViolated);
  EXPECT_STREQ(reason_name(s.hold_reason()), "mpc_state_rows_violated");
  in.mpc_state_rows_violated = false;
  for (std::uint32_t i = 1; i < config.resume_cycles; ++i) EXPECT_EQ(s.step(in).mode, Mode::kHold);
  EXPECT_EQ(s.step(in).mode, Mode::kInsertion);
}

TEST(Supervisor, UncertainPredictionHoldsAtOnceAndResumesWhenItShrinks) {
  const SupervisorConfig config;
  Supervisor s = in_insertion(config);
  SupervisorInputs in = ready_inputs();
  in.prediction_std_mm = 0.9 * config.max_prediction_std_mm;
  EXPECT_EQ(s.step(in).mode, Mode::kInsertion);
  in.prediction_std_mm = 1.1 * config.max_prediction_std_mm;
  EXPECT_EQ(s.step(in).mode, Mode::kHold)
      << "no strikes: the uncertainty is already a smoothed signal";
  EXPECT_EQ(s.hold_reason(), Reason::kPredictionUncertain);
  in.prediction_std_mm = 0.5;
  for (std::uint32_t i = 1; i < config.resume_cycles; ++i) EXPECT_EQ(s.step(in).mode, Mode::kHold);
  EXPECT_EQ(s.step(in).mode, Mode::kInsertion);
  in.prediction_std_mm = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(s.step(in).mode, Mode::kHold) << "a NaN uncertainty is no certainty";
  EXPECT_EQ(s.hold_reason(), Reason::kPredictionUncertain);
}

TEST(Supervisor, TransitionLogKeepsTheNewestEntries) {
  TransitionLog log;
  for (std::uint64_t i = 0; i < 100; ++i)
    log.push(Transition{i, Mode::kHold, Mode::kInsertion, Reason::kNone});
  EXPECT_EQ(log.size(), TransitionLog::kCapacity);
  EXPECT_EQ(log.total, 100u);
  EXPECT_EQ(log.at(0).cycle, 100u - TransitionLog::kCapacity);
  EXPECT_EQ(log.at(TransitionLog::kCapacity - 1).cycle, 99u);
}

TEST(Supervisor, UnreachableReferenceHoldsUntilRetract) {
  for (int variant = 0; variant < 2; ++variant) {
    const SupervisorConfig config;
    Supervisor s = in_insertion(config);
    SupervisorInputs in = ready_inputs();
    if (variant == 0)
      in.reference_failed = true;
    else
      in.reference_error_mm = config.max_reference_error_mm * 1.01;
    SupervisorOutputs out = s.step(in);
    EXPECT_EQ(out.mode, Mode::kHold);
    EXPECT_FALSE(out.advance_path);
    EXPECT_EQ(s.hold_reason(), Reason::kReferenceUnreachable);
    // Holding, the window stops looking ahead and the error vanishes: still no resume...
    in = ready_inputs();
    in.reference_error_mm = config.max_reference_error_mm * 0.99;
    for (std::uint32_t k = 0; k < config.max_hold_cycles; ++k) {
      out = s.step(in);
      ASSERT_EQ(out.mode, Mode::kHold) << "resumed toward an unreachable path at cycle " << k;
      EXPECT_FALSE(out.advance_path);
    }
    // ...until the hold has lasted too long: retract.
    out = s.step(in);
    EXPECT_EQ(out.mode, Mode::kRetract);
  }
}

// Drive supervision every cycle: a drive that faults, quick-stops or leaves Operation enabled
// after start-up stops the system in the same cycle, with its own reason (no EMCY needed).
TEST(Supervisor, DriveStateLostAfterStartupStopsInTheSameCycle) {
  struct Case {
    void (*apply)(SupervisorInputs&);
    Reason reason;
  };
  const Case cases[] = {
      {[](SupervisorInputs& in) {
         in.drive_fault = true;
         in.drives_enabled = false;
       },
       Reason::kDriveFault},
      {[](SupervisorInputs& in) {
         in.drive_quick_stop = true;
         in.drives_enabled = false;
       },
       Reason::kDriveQuickStop},
      {[](SupervisorInputs& in) { in.drives_enabled = false; }, Reason::kDriveDisabled},
      {[](SupervisorInputs& in) { in.command_not_sent = true; }, Reason::kCommandNotSent},
  };
  for (const Case& c : cases) {
    Supervisor s = in_insertion();
    SupervisorInputs in = ready_inputs();
    c.apply(in);
    const SupervisorOutputs out = s.step(in);
    EXPECT_EQ(out.mode, Mode::kFaultStop) << reason_name(c.reason);
    EXPECT_FALSE(out.drives_enabled);
    EXPECT_EQ(s.hold_reason(), c.reason) << reason_name(s.hold_reason());
  }
  // Before start-up is done the drives are not enabled yet: no fault, unless one is in Fault.
  Supervisor s;
  SupervisorInputs in;
  in.gp_window_filled = true;
  EXPECT_EQ(s.step(in).mode, Mode::kStartup);
  in.drive_fault = true;
  EXPECT_EQ(s.step(in).mode, Mode::kFaultStop);
  EXPECT_EQ(s.hold_reason(), Reason::kDriveFault);
}

TEST(Supervisor, FollowingErrorStopsInTheSameCycleNaNToo) {
  const SupervisorConfig config;
  for (const double e :
       {config.max_following_error_rad_s * 1.01, std::numeric_limits<double>::quiet_NaN()}) {
    Supervisor s = in_insertion(config);
    SupervisorInputs in = ready_inputs();
    in.following_error_rad_s = config.max_following_error_rad_s * 0.99;
    EXPECT_EQ(s.step(in).mode, Mode::kInsertion);
    in.following_error_rad_s = e;
    EXPECT_EQ(s.step(in).mode, Mode::kFaultStop);
    EXPECT_EQ(s.hold_reason(), Reason::kFollowingError);
  }
}

// A NaN innovation is no evidence of trust: it counts as a strike and never resets the count.
TEST(Supervisor, NonFiniteInnovationCountsAsAStrike) {
  const SupervisorConfig config;
  for (const double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    Supervisor s = in_insertion(config);
    SupervisorInputs in = ready_inputs();
    in.new_tracker_sample = true;
    SupervisorOutputs out;
    for (std::uint32_t k = 0; k < config.innovation_strikes; ++k) {
      // Alternate a large innovation with the bad one: both are strikes.
      in.innovation = (k % 2 == 0) ? config.innovation_threshold * 2.0 : bad;
      out = s.step(in);
    }
    EXPECT_EQ(out.mode, Mode::kHold);
    EXPECT_EQ(s.hold_reason(), Reason::kPredictionUntrusted);
  }
}

// The unreachable-reference hold keeps its cause: a later, resumable cause (tracking stale)
// neither replaces it nor lets it resume when that cause clears.
TEST(Supervisor, LatchedUnreachableHoldIsNotOverwrittenByALaterReason) {
  const SupervisorConfig config;
  Supervisor s = in_insertion(config);
  SupervisorInputs in = ready_inputs();
  in.reference_failed = true;
  EXPECT_EQ(s.step(in).mode, Mode::kHold);
  in = ready_inputs();
  in.tracking_age_cycles = config.tracking_stale_cycles + 1;
  for (int k = 0; k < 10; ++k) s.step(in);
  EXPECT_EQ(s.hold_reason(), Reason::kReferenceUnreachable);
  in = ready_inputs();
  for (std::uint32_t k = 0; k + 20 < config.max_hold_cycles; ++k) {
    ASSERT_EQ(s.step(in).mode, Mode::kHold) << "resumed toward an unreachable path at cycle " << k;
  }
}

// Deadline misses: k in a row hold (resumable once the loop keeps time again), more stop.
TEST(Supervisor, ConsecutiveDeadlineMissesHoldThenStop) {
  const SupervisorConfig config;
  Supervisor s = in_insertion(config);
  SupervisorInputs in = ready_inputs();
  in.deadline_missed = true;
  for (std::uint32_t k = 1; k < config.deadline_miss_hold_cycles; ++k)
    EXPECT_EQ(s.step(in).mode, Mode::kInsertion);
  EXPECT_EQ(s.step(in).mode, Mode::kHold);
  EXPECT_EQ(s.hold_reason(), Reason::kDeadlineMiss);
  in.deadline_missed = false;  // keeps time again: resumes after resume_cycles
  SupervisorOutputs out;
  for (std::uint32_t k = 0; k <= config.resume_cycles; ++k) out = s.step(in);
  EXPECT_EQ(out.mode, Mode::kInsertion);
  // A miss between misses breaks the row: isolated misses never hold.
  for (int k = 0; k < 100; ++k) {
    in.deadline_missed = k % 2 == 0;
    ASSERT_EQ(s.step(in).mode, Mode::kInsertion);
  }
  in.deadline_missed = true;
  std::uint32_t k = 0;
  while (s.mode() != Mode::kFaultStop && k < 1000) {
    s.step(in);
    ++k;
  }
  EXPECT_EQ(k, config.deadline_miss_stop_cycles);
  EXPECT_EQ(s.hold_reason(), Reason::kDeadlineMiss);
}

// A tip that leaves its reference by more than 1 mm in the insertion latches a hold (never
// resumes by itself, retracts after the hold limit); outside the insertion it is no cause.
TEST(Supervisor, TipErrorInTheInsertionLatchesAHold) {
  const SupervisorConfig config;
  for (const double e :
       {config.max_tip_error_mm * 1.01, std::numeric_limits<double>::quiet_NaN()}) {
    Supervisor s = in_insertion(config);
    SupervisorInputs in = ready_inputs();
    in.tip_error_mm = config.max_tip_error_mm * 0.99;
    EXPECT_EQ(s.step(in).mode, Mode::kInsertion);
    in.tip_error_mm = e;
    EXPECT_EQ(s.step(in).mode, Mode::kHold);
    EXPECT_EQ(s.hold_reason(), Reason::kTipErrorTooLarge);
    in.tip_error_mm = 0.0;
    for (std::uint32_t k = 0; k < config.max_hold_cycles; ++k)
      ASSERT_EQ(s.step(in).mode, Mode::kHold) << k;
    EXPECT_EQ(s.step(in).mode, Mode::kRetract);
  }
  Supervisor s;
  SupervisorInputs in = ready_inputs();
  in.tip_error_mm = 5.0;  // approach: the tip is not in tissue yet
  s.step(in);
  EXPECT_EQ(s.step(in).mode, Mode::kApproach);
}

// The supervisor's inputs are reduced without masking: a NaN, Inf or negative latent variance
// gives a NaN std (the supervisor's "uncertain" guard fires), never 0 ("certain"); a NaN
// element is the maximum (before: a non-finite variance became std 0).
TEST(SupervisorInputs, NonFiniteVarianceAndElementsStayUntrusted) {
  const double nan = std::numeric_limits<double>::quiet_NaN(),
               inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(std::isnan(std_from_variance(nan)));
  EXPECT_TRUE(std::isnan(std_from_variance(inf)));
  EXPECT_TRUE(std::isnan(std_from_variance(-1.0)));
  EXPECT_EQ(std_from_variance(-1e-15), 0.0);
  EXPECT_DOUBLE_EQ(std_from_variance(4.0), 2.0);
  Eigen::Vector3d v(0.1, nan, 0.2);
  EXPECT_TRUE(std::isnan(max_abs(v)));
  v << nan, 0.1, 0.2;
  EXPECT_TRUE(std::isnan(max_abs(v)));
  v << -3.0, 1.0, 2.0;
  EXPECT_EQ(max_abs(v), 3.0);
  // And the supervisor holds on it.
  Supervisor s = in_insertion();
  SupervisorInputs in = ready_inputs();
  in.prediction_std_mm = std_from_variance(nan);
  EXPECT_EQ(s.step(in).mode, Mode::kHold);
  EXPECT_EQ(s.hold_reason(), Reason::kPredictionUncertain);
}

TEST(Supervisor, EveryModeAndReasonHasAName) {
  for (int m = 0; m <= static_cast<int>(Mode::kFaultStop); ++m)
    EXPECT_STRNE(mode_name(static_cast<Mode>(m)), "unknown");
  for (int r = 0; r <= static_cast<int>(Reason::kLast); ++r)
    EXPECT_STRNE(reason_name(static_cast<Reason>(r)), "unknown");
}

}  // namespace
}  // namespace needle::control
