// The closed loop without a bus: the firmware controller (its static instance) drives the
// rigid-body simulator of the LBR (iiwa 7 truth, the controller models a Med 7) through a short
// needle insertion while the target breathes (default scenario: 10 mm cranio-caudal Lujan
// breathing, 0.1 mm tracker noise, 3 % dropouts, 15 ms latency). Scored from the start of the
// insertion: tip vs the GP reference and vs the noise-free truth (the acceptance figures), no joint
// limit violated, the supervisor ends holding at the goal, and step() never allocates.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "firmware/control/controller.hpp"
#include "sim_host/runner/closed_loop.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/default_insertion.hpp"

namespace needle::runner {
namespace {

// 4 s approach, 0.5 s dwell: 10 cm in ~6 s.
SetupOptions short_insertion() { return test::default_insertion(4.0, 0.5); }

struct Scored {
  nlohmann::json summary;
  std::size_t allocations = 0;
  // A cycle that inserted a tracker sample reports the 150 ms std of the cycle before
  // (controller.cpp): its ratio to a fresh evaluation, over those cycles.
  long carried_checked = 0;
  double carried_ratio_min = 1e9, carried_ratio_max = 0.0;
  // The displayed band's variance over the model's predictive variance (latent + noise): the
  // calibration's scale, within its clamp [0.5, 25]; and how many errors it learnt from.
  double band_scale_min = 1e9, band_scale_max = 0.0;
  std::uint32_t band_errors_scored = 0;
};

void check_band(Scored& result) {
  const control::Controller& c = control::controller_instance();
  const control::Telemetry& tel = c.telemetry();
  if (!tel.prediction_valid || !c.predictor().ready()) return;
  for (int i = 0; i < 3; ++i) {
    const double sd = tel.prediction_150ms_std(i);
    const double predictive = sd * sd + c.predictor().axis(i).kernel().noise_variance();
    const double scale =
        tel.prediction_150ms_band_sd(i) * tel.prediction_150ms_band_sd(i) / predictive;
    result.band_scale_min = std::min(result.band_scale_min, scale);
    result.band_scale_max = std::max(result.band_scale_max, scale);
  }
  result.band_errors_scored = tel.band_errors_scored;
}

// Outside step(): the fresh 150 ms latent std of the position axes against what telemetry reports.
void check_carried_variance(Scored& result) {
  const control::Controller& c = control::controller_instance();
  const control::Telemetry& tel = c.telemetry();
  const gp::MotionPredictor& p = c.predictor();
  if (!tel.prediction_valid || !tel.new_sample || !p.ready()) return;
  const double rate = p.phase_clock().rate();
  const double s_target = p.phase_time(tel.prediction_target_t_s);
  gp::AxisPrediction fresh;
  for (int i = 0; i < 3; ++i) {
    p.axis(i).predict(s_target, kSamplePeriod_s * rate, 1, gp::variance_at(0), fresh);
    const double ratio = tel.prediction_150ms_std(i) / std::sqrt(fresh.latent_variance(0));
    result.carried_ratio_min = std::min(result.carried_ratio_min, ratio);
    result.carried_ratio_max = std::max(result.carried_ratio_max, ratio);
  }
  ++result.carried_checked;
}

Scored run(bool reactive, const std::string& name) {
  RunSetup setup;
  SetupOptions o = short_insertion();
  o.reactive = reactive;
  make_setup(o, setup);
  LoopOptions loop;
  loop.bus = Bus::kDirect;
  loop.duration_s = 19.0;  // ~6.3 s GP window fill, 4.5 s approach, 6 s insertion, hold
  loop.out_dir = (std::filesystem::temp_directory_path() / ("needle_it_" + name)).string();
  loop.progress = false;
  std::unique_ptr<test::AllocationGuard> guard;
  Scored result;
  loop.before_step = [&] { guard = std::make_unique<test::AllocationGuard>(); };
  loop.after_step = [&] {
    result.allocations += guard->count();
    guard.reset();
    check_carried_variance(result);
    check_band(result);
  };
  result.summary = run_closed_loop(setup, loop);
  return result;
}

// One predictive and one reactive run (each ~3800 cycles), scored together.
TEST(ClosedLoopDirect, PredictiveInsertionMeetsTheAccuracyFiguresAndBeatsTheReactiveBaseline) {
  const Scored r = run(false, "predictive");
  const nlohmann::json& s = r.summary;
  SCOPED_TRACE(s.dump(1));
  EXPECT_EQ(r.allocations, 0u) << "step() allocated";
  std::printf("carried 150 ms std / fresh, %ld sample cycles: %.4f .. %.4f\n", r.carried_checked,
              r.carried_ratio_min, r.carried_ratio_max);
  EXPECT_GT(r.carried_checked, 500) << "~12 s of 60 Hz samples after the window is full";
  EXPECT_GE(r.carried_ratio_min, 0.95) << "the carried std must not understate the fresh one";
  EXPECT_LE(r.carried_ratio_max, 1.5) << "nor be so cautious that the supervisor holds for nothing";
  std::printf("band variance / predictive variance: %.3f .. %.3f, %u errors learnt from\n",
              r.band_scale_min, r.band_scale_max, r.band_errors_scored);
  EXPECT_GT(r.band_errors_scored, 2000u)
      << "every 60 Hz sample scores the ~4 predictions it passed";
  EXPECT_GE(r.band_scale_min, 0.5 * (1.0 - 1e-9));
  EXPECT_LE(r.band_scale_max, 25.0 * (1.0 + 1e-9));
  EXPECT_GT(r.band_scale_max - r.band_scale_min, 0.01) << "the calibration moved the band";
  EXPECT_GT(s["tip_error_vs_truth_mm"]["samples"].get<int>(), 1000) << "insertion never started";
  EXPECT_EQ(s["supervisor_final_state"], "hold");
  EXPECT_EQ(s["supervisor_final_reason"], "insertion_complete");
  // Ends holding at the moving goal: judged over the last second of the hold.
  EXPECT_EQ(s["final_hold_tip_to_goal_mm"]["samples"].get<int>(), 200);
  EXPECT_LE(s["final_hold_tip_to_goal_mm"]["rms"].get<double>(), 0.1);
  EXPECT_EQ(s["constraint_violations"].get<int>(), 0);
  // Acceptance: tip vs the true target.
  EXPECT_LE(s["tip_error_vs_truth_mm"]["rms"].get<double>(), 0.25);
  EXPECT_LE(s["tip_error_vs_truth_mm"]["max"].get<double>(), 1.0);
  EXPECT_LE(s["tip_error_vs_truth_deg"]["max"].get<double>(), 0.1);
  // Acceptance: tip vs the GP reference.
  EXPECT_LE(s["tip_error_vs_reference_mm"]["max"].get<double>(), 0.1);
  EXPECT_LE(s["tip_error_vs_reference_deg"]["max"].get<double>(), 0.01);

  const Scored b = run(true, "reactive");
  EXPECT_EQ(b.allocations, 0u);
  const double predictive = s["tip_error_vs_truth_mm"]["rms"].get<double>();
  const double reactive = b.summary["tip_error_vs_truth_mm"]["rms"].get<double>();
  RecordProperty("predictive_rms_mm", std::to_string(predictive));
  RecordProperty("reactive_rms_mm", std::to_string(reactive));
  EXPECT_GE(reactive, 2.0 * predictive)
      << "predictive " << predictive << " mm, reactive " << reactive << " mm";
}

}  // namespace
}  // namespace needle::runner
