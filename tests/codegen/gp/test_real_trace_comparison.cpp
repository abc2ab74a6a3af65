// The controller's predictor against the simple predictors on the 18 real breathing traces of
// tests/data/real_traces (10 Hz external markers; fit on the first 60 s, score the rest), both
// at 150 and 300 ms, through gp_eval's engine (codegen/gp/gp_evaluation.hpp).
//  - The harness: every baseline is present and scored on the same samples; the held value's
//    mean 3D RMSE matches the reference measured with another implementation
//    (tests/data/real_traces/README.md: 0.715 mm at 150 ms), and the autoregression's lies
//    within 5 % of its 0.376 mm (its order grid differs slightly).
//  - The predictor's state is reported (phase clock on/off with the reason), the band coverage
//    is a fraction per axis, position-only traces carry no rotation axes.
//  - The controller's band (calibrated on the errors known so far,
//  firmware/gp/band_calibration.hpp)
//    holds 90-98 % of the errors on every trace and axis, at 150 and at 300 ms; the model's own
//    band did not (77-99 % at 150 ms), which shows the check can fail.
//  - The predictor (the GPs stacked with the autoregressions) beats the best baseline on the mean
//    over the traces, and no trace is worse than 1.05 x its own best baseline; the mean ratio
//    stays within 2 % of the value measured at this commit (firmware/gp/README.md has the table).
//    This is NOT yet the target of gp <= 0.90 x the best baseline (see firmware/gp/README.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "codegen/gp/gp_evaluation.hpp"

#ifndef NEEDLE_REAL_TRACES_DIR
#error "NEEDLE_REAL_TRACES_DIR must name tests/data/real_traces"
#endif

namespace needle::codegen {
namespace {

struct HorizonSummary {
  std::map<std::string, double> mean_rmse_3d;
  double worst_ratio = 0.0;
  int traces = 0;
};

class RealTraceComparison : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::vector<std::string> paths;
    for (const auto& f : std::filesystem::directory_iterator(NEEDLE_REAL_TRACES_DIR))
      if (f.path().extension() == ".csv") paths.push_back(f.path().string());
    std::sort(paths.begin(), paths.end());
    for (const std::string& p : paths) {
      const Trace trace = read_trace(p);
      EvalOptions options;
      options.fit.fit_s = 60.0;
      BatchEntry entry;
      entry.trace = std::filesystem::path(p).filename().string();
      for (double h : {150.0, 300.0}) {
        options.horizon_ms = h;
        entry.by_horizon.push_back(evaluate(trace, nullptr, options));
        options.fitted = entry.by_horizon.back().fit;
      }
      entries_->push_back(std::move(entry));
    }
    std::printf("%s", batch_table(*entries_).c_str());
  }
  static HorizonSummary summary(std::size_t h) {
    HorizonSummary s;
    for (const BatchEntry& e : *entries_) {
      const EvalResult& r = e.by_horizon[h];
      s.mean_rmse_3d["gp"] += r.gp.rmse_3d;
      for (const PredictorScore& b : r.baselines) s.mean_rmse_3d[b.name] += b.rmse_3d;
      s.worst_ratio = std::max(s.worst_ratio, r.gp_to_best_baseline);
      ++s.traces;
    }
    for (auto& [name, v] : s.mean_rmse_3d) v /= s.traces;
    return s;
  }
  static double best_baseline_mean(const HorizonSummary& s) {
    double best = 1e300;
    for (const auto& [name, v] : s.mean_rmse_3d)
      if (name != "gp") best = std::min(best, v);
    return best;
  }
  static inline std::vector<BatchEntry>* entries_ = new std::vector<BatchEntry>();
};

TEST_F(RealTraceComparison, EighteenTracesEveryBaselineSameSamples) {
  ASSERT_EQ(entries_->size(), 18u);
  for (const BatchEntry& e : *entries_) {
    for (const EvalResult& r : e.by_horizon) {
      ASSERT_EQ(r.axis_names.size(), 3u) << e.trace << ": position-only trace";
      std::vector<std::string> names;
      for (const PredictorScore& b : r.baselines) names.push_back(b.name);
      EXPECT_EQ(names, (std::vector<std::string>{"hold", "linear", "kalman", "ar", "ar_xyz"}))
          << e.trace;
      const long count = r.gp.axes[0].count;
      EXPECT_GT(count, 100) << e.trace;
      for (const PredictorScore& b : r.baselines) {
        ASSERT_EQ(b.axes.size(), 3u);
        for (const AxisScore& a : b.axes) {
          EXPECT_EQ(a.count, count) << e.trace << " " << b.name;
          EXPECT_TRUE(std::isfinite(a.rmse) && a.rmse > 0.0) << e.trace << " " << b.name;
        }
        EXPECT_FALSE(b.name != "hold" && b.choice.empty())
            << e.trace << " " << b.name << ": tuning not recorded";
      }
      ASSERT_EQ(r.band_2sigma_fraction.size(), 3u);
      for (double f : r.band_2sigma_fraction) EXPECT_TRUE(f >= 0.0 && f <= 1.0) << e.trace;
      EXPECT_TRUE(r.state.phase_clock_enabled || !r.state.phase_clock_note.empty())
          << e.trace << ": clock off without a reason";
      const nlohmann::json j = to_json(r);
      EXPECT_TRUE(j["predictors"]["ar"].contains("rmse_3d"));
      EXPECT_TRUE(j["predictors"]["gp"]["z_mm"].contains("rmse"));
      EXPECT_FALSE(j["predictors"]["gp"].contains("a_deg")) << "absent axes are skipped";
      EXPECT_TRUE(j["predictor_state"].contains("phase_clock"));
    }
  }
}

TEST_F(RealTraceComparison, BaselinesReproduceTheReferenceMeasurement) {
  const HorizonSummary s150 = summary(0);
  EXPECT_NEAR(s150.mean_rmse_3d.at("hold"), 0.715, 0.004);
  EXPECT_NEAR(s150.mean_rmse_3d.at("ar"), 0.376, 0.05 * 0.376);
  EXPECT_NEAR(s150.mean_rmse_3d.at("ar_xyz"), 0.375, 0.05 * 0.375);
  const HorizonSummary s300 = summary(1);
  EXPECT_NEAR(s300.mean_rmse_3d.at("hold"), 1.374, 0.008);
  EXPECT_NEAR(s300.mean_rmse_3d.at("ar"), 0.755, 0.05 * 0.755);
  // Tuned on the fit interval, never better than the hindsight figures (0.442 and 0.415 at 150 ms).
  EXPECT_GT(s150.mean_rmse_3d.at("linear"), 0.442 - 0.005);
}

TEST_F(RealTraceComparison, CalibratedBandHoldsNinetyToNinetyEightPercentOnEveryTrace) {
  int model_outside = 0;
  for (const BatchEntry& e : *entries_) {
    for (const EvalResult& r : e.by_horizon) {
      ASSERT_EQ(r.band_2sigma_fraction.size(), r.band_2sigma_fraction_model.size());
      for (std::size_t a = 0; a < r.band_2sigma_fraction.size(); ++a) {
        const double f = r.band_2sigma_fraction[a];
        EXPECT_TRUE(f >= 0.90 && f <= 0.98)
            << e.trace << " " << r.horizon_ms << " ms " << r.axis_names[a] << ": " << f;
        const double model = r.band_2sigma_fraction_model[a];
        model_outside += (model >= 0.90 && model <= 0.98) ? 0 : 1;
      }
    }
  }
  std::printf("model's own band outside 90-98 %%: %d of 108 (trace, horizon, axis)\n",
              model_outside);
  EXPECT_GT(model_outside, 0) << "the uncalibrated band should miss somewhere";
}

TEST_F(RealTraceComparison, PredictorBeatsTheBestBaselineAndNoTraceIsWorseThanFivePercent) {
  // Measured at this commit (firmware/gp/README.md): mean ratio at 150 and 300 ms.
  const double measured[2] = {0.960, 0.953};
  for (std::size_t h = 0; h < 2; ++h) {
    const HorizonSummary s = summary(h);
    const double mean_ratio = s.mean_rmse_3d.at("gp") / best_baseline_mean(s);
    std::printf("%s ms: mean gp / mean best baseline %.3f, worst trace %.3f\n",
                h == 0 ? "150" : "300", mean_ratio, s.worst_ratio);
    EXPECT_LT(mean_ratio, 1.0) << "the predictor beats the best simple predictor";
    EXPECT_LE(mean_ratio, 1.02 * measured[h]);
    EXPECT_LE(s.worst_ratio, 1.05) << "no trace worse than 1.05 x its own best baseline";
  }
}

}  // namespace
}  // namespace needle::codegen
