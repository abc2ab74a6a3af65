// The interpolated horizon (hermite_horizon.hpp): exact on cubics (the analytic property of
// cubic Hermite), equal to the exact GP at the knots and within the stated error elsewhere on a
// full window of noisy breathing, variance where it was asked for.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "firmware/gp/hermite_horizon.hpp"
#include "firmware/gp/motion_predictor.hpp"

namespace needle::gp {
namespace {

TEST(HermiteHorizon, ReproducesACubicAndItsDerivativeExactly) {
  auto cubic = [](double t) { return 2.0 - 3.0 * t + 40.0 * t * t - 150.0 * t * t * t; };
  auto slope = [](double t) { return -3.0 + 80.0 * t - 450.0 * t * t; };
  const double s_first = 0.0123, s_last = s_first + kHorizonSteps * kSamplePeriod_s;
  HorizonKnots knots = knots_covering(s_first, s_last);
  ASSERT_EQ(knots.count, 5) << "0, 50, ..., 200 ms";
  for (int j = 0; j < knots.count; ++j) {
    knots.mean[j] = cubic(knots.time_s(j));
    knots.rate[j] = slope(knots.time_s(j));
  }
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double s = s_first + k * kSamplePeriod_s;
    double mean = 0.0, rate = 0.0;
    interpolate_knots(knots, s, mean, rate);
    EXPECT_NEAR(mean, cubic(s), 1e-12) << k;
    EXPECT_NEAR(rate, slope(s), 1e-10) << k;
  }
}

TEST(HermiteHorizon, KnotsAreGridPointsCoveringTheSpan) {
  const HorizonKnots aligned = knots_covering(0.1, 0.25);
  EXPECT_EQ(aligned.count, 4);
  EXPECT_DOUBLE_EQ(aligned.time_s(0), 0.1);
  EXPECT_DOUBLE_EQ(aligned.time_s(3), 0.25);
  const HorizonKnots negative = knots_covering(-0.07, 0.08);
  EXPECT_EQ(negative.count, 5);
  EXPECT_DOUBLE_EQ(negative.time_s(0), -0.1);
  EXPECT_DOUBLE_EQ(negative.time_s(4), 0.1);
  // The phase clock's fastest rate (2) doubles the span: 8 knots at most.
  EXPECT_EQ(knots_covering(0.001, 0.301).count, 8);
  EXPECT_EQ(knots_covering(0.001, 0.351).count, 0) << "too many: the caller evaluates exactly";
  EXPECT_EQ(knots_covering(std::nan(""), 1.0).count, 0);
}

// A knot's cached kernel row is carried through appends, bin merges, deferred drops and trims:
// its mean and rate stay those of an exact evaluation, for knots cached long ago and new ones.
TEST(HermiteHorizon, CachedKnotRowsStayExactThroughInsertsAndDrops) {
  auto gp = std::make_unique<SlidingWindowGp>();
  ASSERT_EQ(gp->configure({44.7, 7.16, 2.23, 4.15, 0.0101}, 40, 0.05), WindowConfigError::kNone);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.1);
  AxisPrediction exact;
  double worst = 0.0;
  int compared = 0;
  for (int i = 0; i < 600; ++i) {  // 10 s at 60 Hz: 40 bins of 50 ms fill in 2 s, then slide
    const double t = i / 60.0;
    const double y = -10.0 * std::pow(std::cos(M_PI * t / 4.0), 4) + noise(rng);
    ASSERT_TRUE(gp->insert(t, y, t, OldestBin::kKeepUntilTrim).inserted);
    if (i % 5 == 0) gp->trim();  // sometimes late: the next new bin then drops first
    // The knots a horizon starting now would use (some cached i cycles ago, one new).
    const HorizonKnots knots = knots_covering(t, t + kHorizonSteps * kSamplePeriod_s);
    for (int j = 0; j < knots.count; ++j) {
      double mean = 0.0, rate = 0.0;
      gp->predict_at_knot(knots.time_s(j), true, mean, rate);
      gp->predict(knots.time_s(j), kSamplePeriod_s, 1, 0u, exact);
      const double scale = 1.0 + std::abs(exact.mean(0)) + std::abs(exact.mean_rate(0));
      worst = std::fmax(worst, std::abs(mean - exact.mean(0)) / scale);
      worst = std::fmax(worst, std::abs(rate - exact.mean_rate(0)) / scale);
      ++compared;
    }
  }
  EXPECT_GT(compared, 2000);
  EXPECT_LE(worst, 1e-10);  // measured 1.7e-12: rounding in sums of k alpha terms larger than them
}

MotionPredictorConfig breathing_config(bool interpolate) {
  MotionPredictorConfig config;
  // The fitted x axis of tests/data/closed_loop_gp_parameters.json on every axis.
  for (auto& h : config.axes) h = {44.7, 7.16, 2.23, 4.15, 0.0101};
  config.interpolate_horizon = interpolate;
  return config;
}

TEST(HermiteHorizon, InterpolatedPredictorMatchesTheExactOneOnNoisyBreathing) {
  auto exact = std::make_unique<MotionPredictor>();
  auto fast = std::make_unique<MotionPredictor>();
  ASSERT_TRUE(exact->configure(breathing_config(false)).ok());
  ASSERT_TRUE(fast->configure(breathing_config(true)).ok());
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1);
  auto a = std::make_unique<HorizonPrediction>();
  auto b = std::make_unique<HorizonPrediction>();
  double worst_mean = 0.0, worst_rate = 0.0;
  for (int i = 0; i < 900; ++i) {  // 15 s at 60 Hz: a full window, then sliding
    const double t = i / 60.0;
    Coordinates c;
    for (int axis = 0; axis < kGpOutputs; ++axis)
      c(axis) = -10.0 * std::pow(std::cos(M_PI * t / (4.0 + 0.1 * axis) + axis), 4) + noise(rng);
    ASSERT_EQ(exact->add_coordinates(t, c), SampleVerdict::kAccepted);
    ASSERT_EQ(fast->add_coordinates(t, c), SampleVerdict::kAccepted);
    if (i < 300 || i % 7 != 0) continue;
    // Every 7th sample of 60 Hz: the horizon starts at every offset from the 50 ms knot grid.
    const double t_first = t + 0.0123;
    exact->predict_horizon(t_first, *a, kVarianceFirstAndLast | variance_at(12));
    fast->predict_horizon(t_first, *b, kVarianceFirstAndLast | variance_at(12));
    worst_mean = std::fmax(worst_mean, (a->mean - b->mean).cwiseAbs().maxCoeff());
    worst_rate = std::fmax(worst_rate, (a->mean_rate - b->mean_rate).cwiseAbs().maxCoeff());
    for (int axis = 0; axis < kGpOutputs; ++axis) {
      for (int k : {0, 12, kHorizonPoints - 1}) {
        ASSERT_NEAR(b->latent_variance(axis, k), a->latent_variance(axis, k), 1e-9)
            << "variance at " << k;
      }
      ASSERT_TRUE(std::isnan(b->latent_variance(axis, 13)));
    }
  }
  char text[64];
  std::snprintf(text, sizeof text, "%.3g mm, %.3g mm/s", worst_mean, worst_rate);
  RecordProperty("worst_difference", text);
  EXPECT_LT(worst_mean, 1e-5) << "mm";  // measured 2.5e-6 (the header's analytic bound: 1.7e-4)
  EXPECT_LT(worst_rate, 3e-3) << "mm/s";
  EXPECT_GT(worst_mean, 0.0) << "the comparison compared something";
}

}  // namespace
}  // namespace needle::gp
