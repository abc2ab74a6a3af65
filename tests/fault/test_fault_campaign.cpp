// Seeded randomised fault campaign: each run injects 1..3 faults drawn from the classes of this
// directory's tests (drive fault with or without its EMCY, lost heartbeat, frame loss, spoofed
// feedback, bus-off, MPC iteration caps, tracker outliers / marker swap / frozen stream) at random
// times in the insertion, closed loop on the in-process bus, lockstep, and checks in every run:
//   - every injected fault is detected (an unplanned hold, retract or fault stop at or after the
//     first onset) or provably harmless (the run completes with tip vs truth <= 1 mm);
//   - after a fault stop the tip moves <= 1 mm (measured tip, base frame); in a hold or stop the
//     path never advances;
//   - no run ends green (insertion_complete without any unplanned hold or stop) with a tip
//     error vs truth above 1 mm.
// NEEDLE_CAMPAIGN_RUNS sets the number of runs (default 50: CI), NEEDLE_CAMPAIGN_SEED the seed,
// NEEDLE_CAMPAIGN_FIRST the first run executed (replay), NEEDLE_CAMPAIGN_TRACE prints the tip
// motion after a stop per cycle.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>
#include <string>

#include "tests/fault/fault_run.hpp"

namespace needle::fault {
namespace {

using control::Mode;

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::atoi(v) : fallback;
}

// The insertion runs ~8.9 .. 14.9 s (fault_run.hpp); onsets in 9.5 .. 13.5 s.
struct Draw {
  std::mt19937_64 rng;
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
  int integer(int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); }
};

// Adds one random fault to `c`; returns its name.
std::string add_random_fault(Draw& d, FaultCase& c,
                             std::vector<std::function<void(runner::RunSetup&)>>& edits,
                             std::uint32_t& cap_cycles, double& cap_at_s) {
  const double at = d.uniform(9.5, 13.5);
  const auto node = static_cast<std::uint8_t>(d.integer(1, 7));
  const int kind = d.integer(0, 8);
  auto frame_rule = [at](sim::FaultAction action, double p, std::uint32_t id, std::uint32_t mask,
                         double end) {
    sim::FrameFault f;
    f.action = action;
    f.direction = sim::FaultDirection::kBoth;
    f.id = id;
    f.mask = mask;
    f.probability = p;
    f.start_s = at;
    f.end_s = end;
    return f;
  };
  auto timed = [at, node](sim::TimedFault::Kind k) {
    sim::TimedFault f;
    f.kind = k;
    f.at_s = at;
    f.node = node;
    f.emcy_code = 0x2310;
    return f;
  };
  auto tracker = [at](sim::TrackerFault::Kind k, double magnitude_mm, double duration_s) {
    sim::TrackerFault f;
    f.kind = k;
    f.start_s = at;
    f.duration_s = duration_s;
    f.magnitude_mm = magnitude_mm;
    f.probability = 0.3;
    f.direction = {0.0, 1.0, 0.0};
    return f;
  };
  c.onset_s = std::min(c.onset_s, at);
  switch (kind) {
    case 0:
      edits.push_back([=](runner::RunSetup& s) {
        s.scenario.timed_faults.push_back(timed(sim::TimedFault::Kind::kDriveFault));
      });
      return "drive_fault@" + std::to_string(at);
    case 1:
      edits.push_back([=](runner::RunSetup& s) {
        s.scenario.frame_faults.push_back(
            frame_rule(sim::FaultAction::kDrop, 1.0, 0x080u + node, 0x7FF, 1e9));
        s.scenario.timed_faults.push_back(timed(sim::TimedFault::Kind::kDriveFault));
      });
      return "drive_fault_emcy_lost@" + std::to_string(at);
    case 2:
      edits.push_back([=](runner::RunSetup& s) {
        s.scenario.frame_faults.push_back(
            frame_rule(sim::FaultAction::kDrop, 1.0, 0x700u + node, 0x7FF, 1e9));
      });
      return "heartbeat_lost@" + std::to_string(at);
    case 3:
      c.feedback_timeout_us = 30000;
      edits.push_back([=](runner::RunSetup& s) {
        s.scenario.frame_faults.push_back(
            frame_rule(sim::FaultAction::kDrop, 0.01, 0, 0, at + 2.0));
      });
      return "frame_loss_1pc@" + std::to_string(at);
    case 4:
      edits.push_back([=](runner::RunSetup& s) {
        sim::TimedFault f = timed(sim::TimedFault::Kind::kSpoofFeedback);
        f.offset_rad = 0.002;
        s.scenario.timed_faults.push_back(f);
      });
      return "spoof_feedback@" + std::to_string(at);
    case 5:
      c.feedback_timeout_us = 30000;
      edits.push_back([=](runner::RunSetup& s) {
        sim::TimedFault f = timed(sim::TimedFault::Kind::kBusOff);
        f.until_s = at + 0.3;
        s.scenario.timed_faults.push_back(f);
      });
      return "bus_off@" + std::to_string(at);
    case 6:
      cap_cycles = 40;
      cap_at_s = at;
      return "mpc_cap@" + std::to_string(at);
    case 7:
      edits.push_back([=](runner::RunSetup& s) {
        s.scenario.tracker.faults.push_back(tracker(sim::TrackerFault::Kind::kOffset, 20.0, 1.0));
      });
      return "marker_swap@" + std::to_string(at);
    default:
      edits.push_back([=](runner::RunSetup& s) {
        s.scenario.tracker.faults.push_back(tracker(sim::TrackerFault::Kind::kFrozen, 0.0, 0.5));
      });
      return "tracker_frozen@" + std::to_string(at);
  }
}

TEST(FaultCampaign, RandomFaultCombinationsHoldTheInvariants) {
  const int runs = env_int("NEEDLE_CAMPAIGN_RUNS", 50);
  const int first_run =
      env_int("NEEDLE_CAMPAIGN_FIRST", 0);  // replays run k of the seed's sequence
  const auto seed = static_cast<std::uint64_t>(env_int("NEEDLE_CAMPAIGN_SEED", 16));
  Draw d{std::mt19937_64(seed)};
  int detected = 0, harmless = 0;
  double worst_motion_after_stop_mm = 0.0;
  for (int run = 0; run < runs; ++run) {
    FaultCase c;
    c.name = "campaign_" + std::to_string(run);
    c.onset_s = 1e9;
    c.duration_s = 15.5;
    c.write_run_csv = false;
    std::vector<std::function<void(runner::RunSetup&)>> edits;
    std::uint32_t cap_cycles = 0;
    double cap_at_s = -1.0;
    std::string faults;
    const int n = d.integer(1, 3);
    for (int i = 0; i < n; ++i)
      faults += (i ? "+" : "") + add_random_fault(d, c, edits, cap_cycles, cap_at_s);
    if (run < first_run) continue;  // drawn (the sequence stays the seed's), not run
    c.modify = [edits](runner::RunSetup& s) {
      for (const auto& e : edits) e(s);
    };
    // Tip at the first fault stop and its largest displacement afterwards.
    bool stopped = false, capped = false;
    bool have_reference = false;
    Eigen::Vector3d tip_at_stop = Eigen::Vector3d::Zero();
    double motion_after_stop_mm = 0.0;
    c.on_cycle = [&](control::Controller& controller, const control::Telemetry& tel,
                     const runner::CycleContext& ctx) {
      if (cap_cycles > 0 && !capped && ctx.truth_t_s >= cap_at_s) {
        controller.inject_mpc_iteration_cap(cap_cycles);
        capped = true;
      }
      // Measured tips only, and only while the feedback can be trusted (without feedback the
      // telemetry carries the controller's own extrapolation; after spoofing a rogue's values):
      // the reference is the first such tip at or after the stop. Not seen: motion while no
      // feedback arrives (a bus-off) before the first measurement after the stop.
      const bool trusted = tel.joints_valid && !ctx.bus.rogue_sender;
      if (tel.mode == Mode::kFaultStop) stopped = true;
      if (stopped && trusted && !have_reference) {
        tip_at_stop = tel.tip_position_m;
        have_reference = true;
      }
      if (trusted) {
        if (have_reference)
          motion_after_stop_mm =
              std::fmax(motion_after_stop_mm, (tel.tip_position_m - tip_at_stop).norm() * 1e3);
        if (stopped && std::getenv("NEEDLE_CAMPAIGN_TRACE") != nullptr)
          std::printf("t %.3f motion %.3f mm drives_enabled %d\n", ctx.truth_t_s,
                      (tel.tip_position_m - tip_at_stop).norm() * 1e3, tel.drives_enabled);
      }
    };
    const FaultOutcome o = run_fault_case(c);
    SCOPED_TRACE("run " + std::to_string(run) + ": " + faults + " -> " + o.final_state() + " (" +
                 o.final_reason() + ")");
    // Green: completed without any unplanned hold or stop (a run that held was reported to the
    // operator; its tip error, e.g. while holding still on stale tracking, is the hold's).
    const bool completed = o.final_reason() == "insertion_complete";
    const bool green = completed && !o.reacted;
    if (o.reacted)
      ++detected;
    else if (green && o.max_tip_error_mm() <= 1.0)
      ++harmless;
    EXPECT_TRUE(o.reacted || (green && o.max_tip_error_mm() <= 1.0))
        << "undetected fault with tip error " << o.max_tip_error_mm() << " mm";
    EXPECT_FALSE(green && o.max_tip_error_mm() > 1.0)
        << "green run with tip error " << o.max_tip_error_mm() << " mm";
    EXPECT_LE(motion_after_stop_mm, 1.0) << "tip moved after the fault stop";
    EXPECT_EQ(o.hold_cycles_path_advanced, 0u);
    EXPECT_EQ(o.stop_cycles_drives_enabled, 0u);
    worst_motion_after_stop_mm = std::fmax(worst_motion_after_stop_mm, motion_after_stop_mm);
    std::printf(
        "campaign %3d: %-70s -> %s (%s), reaction %lld cycles, tip vs truth max %.3f mm, after "
        "stop %.3f mm\n",
        run, faults.c_str(), o.final_state().c_str(), o.final_reason().c_str(),
        static_cast<long long>(o.reaction_cycles), o.max_tip_error_mm(), motion_after_stop_mm);
  }
  std::printf(
      "campaign: %d runs (seed %llu): %d detected, %d harmless; worst tip motion after a fault "
      "stop %.3f mm\n",
      runs, static_cast<unsigned long long>(seed), detected, harmless, worst_motion_after_stop_mm);
}

}  // namespace
}  // namespace needle::fault
