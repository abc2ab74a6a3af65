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
  const double step = kSamplePeriod_s;
  AxisPrediction knots, out;
  for (int j = 0; j < kHorizonKnots; ++j) {
    const double t = j * kHorizonKnotStride * step;
    knots.mean(j) = cubic(t);
    knots.mean_rate(j) = slope(t);
    knots.latent_variance(j) = j;
  }
  interpolate_horizon(knots, step, out);
  for (int k = 0; k < kHorizonPoints; ++k) {
    EXPECT_NEAR(out.mean(k), cubic(k * step), 1e-12) << k;
    EXPECT_NEAR(out.mean_rate(k), slope(k * step), 1e-10) << k;
    if (k % kHorizonKnotStride == 0) {
      EXPECT_EQ(out.latent_variance(k), k / kHorizonKnotStride);
    } else {
      EXPECT_TRUE(std::isnan(out.latent_variance(k)));
    }
  }
}

TEST(HermiteHorizon, VarianceMaskMapsPointsToKnots) {
  std::uint32_t off = 0;
  const std::uint32_t knots = knot_variance_mask(kVarianceFirstAndLast, off);
  EXPECT_EQ(knots, variance_at(0) | variance_at(kHorizonKnots - 1));
  EXPECT_EQ(off, 0u);
  knot_variance_mask(variance_at(7) | variance_at(10), off);
  EXPECT_EQ(off, variance_at(7));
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
    const double t_first = t + 0.0123;
    exact->predict_horizon(t_first, *a, kVarianceFirstAndLast | variance_at(12));
    fast->predict_horizon(t_first, *b, kVarianceFirstAndLast | variance_at(12));
    worst_mean = std::fmax(worst_mean, (a->mean - b->mean).cwiseAbs().maxCoeff());
    worst_rate = std::fmax(worst_rate, (a->mean_rate - b->mean_rate).cwiseAbs().maxCoeff());
    for (int k = 0; k < kHorizonPoints; k += kHorizonKnotStride) {
      ASSERT_NEAR(b->mean(0, k), a->mean(0, k), 1e-9) << "knots are exact";
    }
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
