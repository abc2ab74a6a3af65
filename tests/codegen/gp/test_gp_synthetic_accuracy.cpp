// 150 ms-ahead accuracy on synthetic breathing (sim_host/motion), measured by gp_eval's engine
// (fit on the first part, frozen, causal walk) and scored against the noise-free truth.
//  - the issue's scenario (10 mm, 4 s, 5 % period and amplitude variation, 0.1 mm noise, 60 Hz,
//    3 % dropouts) and the same without variation: GP RMSE below the 0.1 mm noise and at most
//    0.7x the best linear extrapolation, per axis. The varying period needs the breathing phase
//    clock (firmware/gp/breathing_phase_clock.hpp): without it this scenario gave 0.145 mm.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "codegen/gp/gp_evaluation.hpp"
#include "sim_host/motion/breathing_motion.hpp"

namespace needle::codegen {
namespace {

// Trace length: NEEDLE_GP_ACCURACY_SECONDS (default 100 s: 30 s fit + 70 s scored); the cross
// and debug builds run a shorter trace (the fit dominates there).
double trace_seconds() {
  const char* text = std::getenv("NEEDLE_GP_ACCURACY_SECONDS");
  const double s = text != nullptr ? std::strtod(text, nullptr) : 100.0;
  return s >= 45.0 ? s : 100.0;
}

EvalResult run(const sim::BreathingConfig& motion) {
  const sim::BreathingTraces traces = sim::generate_breathing(motion);
  EvalOptions options;
  options.horizon_ms = 150.0;
  options.fit.fit_s = 30.0;
  options.fit.fit.starts = 2;
  options.baselines = false;  // hold and linear only: the AR baselines are for real traces
                              // (tests/codegen/gp/test_real_trace_comparison.cpp)
  const EvalResult r = evaluate(traces.measured, &traces.truth, options);
  std::printf("%s", to_table(r).c_str());
  return r;
}

sim::BreathingConfig issue_scenario() {
  sim::BreathingConfig c;
  c.duration_s = trace_seconds();
  c.period_s = 4.0;
  c.amplitude_mm = {10.0, 10.0, 10.0};
  c.period_variation = 0.05;
  c.amplitude_variation = 0.05;
  c.noise_sd_mm = 0.1;
  c.sample_rate_hz = 60.0;
  c.dropout_probability = 0.03;
  c.seed = 7;
  return c;
}

TEST(GpSyntheticAccuracy, ConstantBreathingBeatsNoiseAndLinearExtrapolation) {
  sim::BreathingConfig c = issue_scenario();
  c.period_variation = 0.0;
  c.amplitude_variation = 0.0;
  const EvalResult r = run(c);
  ASSERT_EQ(r.gp.axes.size(), 3u);
  for (std::size_t a = 0; a < 3; ++a) {
    EXPECT_LT(r.gp.axes[a].rmse, 0.1) << r.axis_names[a];
    EXPECT_LE(r.gp.axes[a].rmse, 0.7 * r.linear.axes[a].rmse) << r.axis_names[a];
    EXPECT_GT(r.gp.axes[a].count, static_cast<long>((trace_seconds() - 31.0) * 50.0))
        << "60 Hz less dropouts";
  }
}

TEST(GpSyntheticAccuracy, VaryingBreathingBeatsNoiseAndLinearExtrapolation) {
  const EvalResult r = run(issue_scenario());
  ASSERT_EQ(r.gp.axes.size(), 3u);
  for (std::size_t a = 0; a < 3; ++a) {
    EXPECT_LT(r.gp.axes[a].rmse, 0.1) << r.axis_names[a];
    EXPECT_LE(r.gp.axes[a].rmse, 0.7 * r.linear.axes[a].rmse) << r.axis_names[a];
    EXPECT_LT(r.gp.axes[a].rmse, r.hold.axes[a].rmse) << r.axis_names[a];
    RecordProperty(r.axis_names[a] + "_gp_rmse_mm", std::to_string(r.gp.axes[a].rmse));
  }
  EXPECT_GE(r.linear.k, 2);
  EXPECT_LE(r.linear.k, 10);
}

}  // namespace
}  // namespace needle::codegen
