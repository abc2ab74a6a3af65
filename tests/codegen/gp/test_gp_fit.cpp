// The offline fit: analytic LML gradient against central differences, LML against the
// scikit-learn window oracle, the period estimate, a fit recovering a known period, the bound
// warning, and the GP parameter file (round trip, range errors).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "codegen/gp/gp_parameter_file.hpp"
#include "codegen/gp/hyperparameter_fit.hpp"
#include "codegen/gp/trace_fit.hpp"
#include "codegen/gp/window_likelihood.hpp"
#include "codegen/param_file/param_file.hpp"
#include "tests/support/test_data.hpp"

namespace needle::codegen {
namespace {

TEST(WindowLikelihood, AgreesWithTheScikitLearnOracle) {
  const nlohmann::json oracle = test::load_json("gp_window_oracle.json");
  ASSERT_FALSE(oracle.is_null());
  const nlohmann::json& hj = oracle["hyperparameters"];
  const gp::QuasiPeriodicHyperparameters h{hj["c"].get<double>(), hj["l"].get<double>(),
                                           hj["lp"].get<double>(), hj["p"].get<double>(),
                                           hj["sn2"].get<double>()};
  for (const nlohmann::json& c : oracle["cases"]) {
    const Eigen::VectorXd t = test::to_vector(c["t_train"]);
    Eigen::VectorXd y = test::to_vector(c["y_train"]);
    y.array() -= y.mean();
    const double expected = c["log_marginal_likelihood"].get<double>();
    EXPECT_NEAR(window_log_likelihood(t, y, h, nullptr), expected, 1e-8 * std::abs(expected));
  }
}

TEST(WindowLikelihood, AnalyticGradientMatchesCentralDifferences) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.1);
  Eigen::VectorXd t(80), y(80);
  for (int i = 0; i < 80; ++i) {
    t(i) = 0.07 * i + 0.01 * std::sin(3.0 * i);
    y(i) = -8.0 * std::pow(std::cos(M_PI * t(i) / 3.7), 4) + noise(rng);
  }
  y.array() -= y.mean();
  const gp::QuasiPeriodicHyperparameters h{20.0, 6.0, 1.4, 3.5, 0.02};
  LogHyperparameters g;
  window_log_likelihood(t, y, h, &g);
  const LogHyperparameters x = to_log(h);
  const double step = 1e-5;
  for (int j = 0; j < 5; ++j) {
    LogHyperparameters xp = x, xm = x;
    xp(j) += step;
    xm(j) -= step;
    const double central = (window_log_likelihood(t, y, from_log(xp), nullptr) -
                            window_log_likelihood(t, y, from_log(xm), nullptr)) /
                           (2.0 * step);
    EXPECT_NEAR(g(j), central, 1e-5 * (1.0 + std::abs(central))) << "parameter " << j;
  }
}

struct Synthetic {
  std::vector<double> t, y;
};

Synthetic periodic_data(double period_s, double duration_s, double noise_sd) {
  Synthetic s;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, noise_sd);
  for (double t = 0.0; t < duration_s; t += 1.0 / 60.0) {
    s.t.push_back(t);
    s.y.push_back(-10.0 * std::pow(std::cos(M_PI * t / period_s), 4) + noise(rng));
  }
  return s;
}

TEST(HyperparameterFit, PeriodEstimateAndNoiseEstimateFindTheTruth) {
  const Synthetic s = periodic_data(4.6, 60.0, 0.1);
  EXPECT_NEAR(estimate_period_s(s.t, s.y, 0.0, 60.0, 1.0, 10.0), 4.6, 0.05);
  EXPECT_NEAR(std::sqrt(estimate_noise_variance(s.y)), 0.1, 0.01);
  const std::vector<double> flat(s.t.size(), 1.0);
  EXPECT_LE(estimate_period_s(s.t, flat, 0.0, 60.0, 1.0, 10.0), 0.0) << "no period in a constant";
}

TEST(HyperparameterFit, RecoversThePeriodAndNoiseOfSyntheticBreathing) {
  const Synthetic s = periodic_data(4.6, 30.0, 0.1);
  const std::vector<FitSegment> segments = make_fit_segments(s.t, s.y, 0.0, 30.0, 0.030, 200);
  ASSERT_EQ(segments.size(), 4u);  // 60 Hz decimated to 33 ms: 200 samples span 6.6 s
  EXPECT_GE(segments[0].t_s(199) - segments[0].t_s(0), 199 * 0.030);
  FitOptions options;
  options.starts = 2;
  const AxisFit fit = fit_axis(segments, estimate_period_s(s.t, s.y, 0.0, 30.0, 1.0, 10.0),
                               estimate_noise_variance(s.y), options);
  EXPECT_NEAR(fit.hyperparameters.period_s, 4.6, 0.02);
  EXPECT_NEAR(fit.hyperparameters.noise_variance, 0.01, 0.003);
  // The chosen start is at least as likely as the others that ended inside the bounds.
  for (const FitStart& st : fit.starts)
    if (st.on_bound.empty()) {
      EXPECT_GE(fit.lml, st.lml - 1e-9);
    }
  // Better than the degenerate start of DESIGN.md (length-scale 1 s, periodic part off).
  EXPECT_GT(fit.lml,
            segments_log_likelihood(
                segments, {fit.hyperparameters.signal_variance, 1.0, 100.0, 10.0, 0.01}, nullptr));
}

TEST(HyperparameterFit, WarnsWhenEveryStartEndsOnABound) {
  // 200 samples at 5 ms (1 s) of slow motion: the periodic part collapses (DESIGN.md 3).
  const Synthetic s = periodic_data(4.0, 1.0, 0.1);
  const std::vector<FitSegment> segments = make_fit_segments(s.t, s.y, 0.0, 1.0, 0.0, 200);
  FitOptions options;
  options.starts = 2;
  options.bounds.upper.length_scale_s = 2.0;  // slow drift pushes l up: make the bound reachable
  const AxisFit fit = fit_axis(segments, 4.0, 0.01, options);
  EXPECT_TRUE(fit.on_bound);
  ASSERT_FALSE(fit.warnings.empty());
  EXPECT_NE(fit.warnings.back().find("bound"), std::string::npos);
}

TEST(GpParameterFile, RoundTripsAndRejectsOutOfRangeValues) {
  GpParameterSet set;
  for (int a = 0; a < kGpOutputs; ++a) {
    set.axes[static_cast<std::size_t>(a)] = {30.0 + a, 12.0, 1.3, 4.1, 0.02};
    set.fitted[static_cast<std::size_t>(a)] = a < 3;
  }
  set.window_samples = 180;
  const std::string path = ::testing::TempDir() + "needle_gp_params_test.json";
  write_gp_parameters(path, set);
  const GpParameterSet back = read_gp_parameters(path);
  EXPECT_EQ(back.window_samples, 180);
  EXPECT_DOUBLE_EQ(back.axes[4].signal_variance, 34.0);
  EXPECT_FALSE(back.fitted[4]);
  std::remove(path.c_str());

  nlohmann::json payload = to_payload(set);
  payload["axes"][3]["period_s"] = 0.0;
  try {
    from_payload(payload);
    ADD_FAILURE() << "period 0 accepted";
  } catch (const ParamFileError& e) {
    EXPECT_NE(std::string(e.what()).find("payload.axes[3].period_s"), std::string::npos)
        << e.what();
  }
  payload = to_payload(set);
  payload["axes"][0]["noise_variance"] =
      1e-11;  // inside the field range, below the firmware's conditioning floor
  EXPECT_THROW(from_payload(payload), ParamFileError);
  payload = to_payload(set);
  payload["axes"].erase(5);
  EXPECT_THROW(from_payload(payload), ParamFileError);
}

TEST(GpParameterFile, PhaseClockRoundTripsAndIsChecked) {
  GpParameterSet set;
  const GpParameterSet without = from_payload(to_payload(set));
  EXPECT_EQ(without.phase_clock.reference_period_s, 0.0) << "absent: the GPs run on tracker time";
  set.phase_clock.reference_period_s = 3.95;
  set.phase_clock.reference_axis = 2;
  set.phase_clock.min_hysteresis = 0.5;
  const GpParameterSet back = from_payload(to_payload(set));
  EXPECT_DOUBLE_EQ(back.phase_clock.reference_period_s, 3.95);
  EXPECT_EQ(back.phase_clock.reference_axis, 2);
  EXPECT_DOUBLE_EQ(back.phase_clock.min_hysteresis, 0.5);
  EXPECT_DOUBLE_EQ(predictor_config(back, gp::TrackedPose{}).phase_clock.reference_period_s, 3.95);

  nlohmann::json payload = to_payload(set);
  payload["phase_clock"]["reference_axis"] = "w_mm";
  EXPECT_THROW(from_payload(payload), ParamFileError);
  payload = to_payload(set);
  payload["phase_clock"]["reference_period_s"] = 0.1;
  EXPECT_THROW(from_payload(payload), ParamFileError);
  payload = to_payload(set);
  payload["phase_clock"].erase("min_hysteresis");
  EXPECT_THROW(from_payload(payload), ParamFileError);
}

// The fit warps its trace with the same clock the predictor will run: on breathing whose period
// drifts, the fitted kernel period is the clock's reference period, whatever the drift.
TEST(TraceFit, FitsInPhaseTimeWithTheReferencePeriod) {
  Trace trace;
  double phase = 0.0;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 0.1);
  for (int k = 0; k < 60 * 40; ++k) {
    const double t = k / 60.0;
    const double period = 3.8 + 0.4 * t / 40.0;  // 3.8 -> 4.2 s
    phase += 2.0 * M_PI / 60.0 / period;
    trace.t_s.push_back(t);
    const double x = -10.0 * std::pow(std::cos(0.5 * phase), 4);
    trace.position_mm.push_back({x + noise(rng), 0.2 * x + noise(rng), 0.3 * x + noise(rng)});
  }
  TraceFitOptions options;
  options.fit_s = 40.0;
  options.fit.starts = 1;
  const TraceFit fit = fit_trace(trace, options);
  const gp::PhaseClockConfig& clock = fit.parameters.phase_clock;
  ASSERT_GT(clock.reference_period_s, 3.6);
  ASSERT_LT(clock.reference_period_s, 4.4);
  EXPECT_EQ(clock.reference_axis, 0) << "the axis with the most motion";
  EXPECT_NEAR(clock.min_hysteresis, 0.5, 0.1) << "5 noise sd";
  EXPECT_NEAR(fit.parameters.axes[0].period_s, clock.reference_period_s,
              0.02 * clock.reference_period_s);
}

}  // namespace
}  // namespace needle::codegen
