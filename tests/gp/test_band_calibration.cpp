// The band calibration (firmware/gp/band_calibration.hpp) against errors of known distribution:
// the scale is the forgotten mean of z^2, measured at the interpolated target time, causal, and
// every input it cannot use is ignored.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "firmware/gp/band_calibration.hpp"

namespace needle::gp {
namespace {

Coordinates constant(double v) { return Coordinates::Constant(v); }

BandCalibration configured(BandCalibrationConfig config = {}) {
  BandCalibration band;
  EXPECT_TRUE(band.configure(config));
  return band;
}

TEST(BandCalibration, ScaleIsTheMeanSquaredStandardisedErrorOfKnownSd) {
  // Predictions claim variance 1 and mean 0, so the measurement is the error: sd 2 on every axis
  // but the last (sd 0.5). Targets fall on sample times (two samples ahead).
  BandCalibration band = configured();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> unit(0.0, 1.0);
  const double tracker_period_s = 0.1, horizon_s = 0.2;
  int inside = 0, scored = 0;
  for (int k = 0; k < 6000; ++k) {  // 600 s, 30 time constants
    const double t = k * tracker_period_s;
    Coordinates value;
    for (int a = 0; a < kGpOutputs; ++a) value(a) = (a < 5 ? 2.0 : 0.25) * unit(rng);
    band.observe(t, value);
    if (k > 600) {  // after 3 time constants: the calibrated band's hits
      const Coordinates scale = band.variance_scale();
      for (int a = 0; a < 5; ++a) inside += std::abs(value(a)) <= 2.0 * std::sqrt(scale(a));
      scored += 5;
    }
    band.record(t + horizon_s, constant(0.0), constant(1.0));
  }
  const Coordinates scale = band.variance_scale();
  // A forgotten mean over ~200 errors (memory 20 s at 10 Hz): about 10 % of 4.
  for (int a = 0; a < 5; ++a) EXPECT_NEAR(scale(a), 4.0, 1.0) << a;
  EXPECT_DOUBLE_EQ(scale(5), 0.25) << "0.0625 clamped to min_scale";
  EXPECT_NEAR(static_cast<double>(inside) / scored, 0.954, 0.02);
  EXPECT_GT(band.scored(), 5900u);
}

TEST(BandCalibration, ErrorIsTakenAtTheInterpolatedTargetTime) {
  BandCalibrationConfig config;
  config.min_weight = 1.0;
  config.min_scale = 1e-6;
  BandCalibration band = configured(config);
  band.observe(1.0, constant(0.0));
  band.record(1.25, constant(1.0), constant(4.0));
  band.observe(1.2, constant(0.0));
  EXPECT_EQ(band.scored(), 0u) << "target time not reached";
  band.observe(1.3, constant(6.0));  // the line gives 3 at 1.25: z = (3 - 1) / 2 = 1
  ASSERT_EQ(band.scored(), 1u);
  EXPECT_NEAR(band.variance_scale()(0), 1.0, 1e-12);
  band.record(1.35, constant(0.0), constant(1.0));
  band.observe(1.4, constant(2.0));  // line 6 -> 2: 4 at 1.35, z^2 = 16
  ASSERT_EQ(band.scored(), 2u);
  // Both within 0.1 s of each other (memory 20 s): weights exp(-0.1 / 20) and 1.
  const double w = std::exp(-0.1 / 20.0);
  EXPECT_NEAR(band.variance_scale()(0), (w * 1.0 + 16.0) / (w + 1.0), 1e-12);
}

TEST(BandCalibration, FollowsAChangeOfErrorLevelWithItsMemory) {
  BandCalibration band = configured();
  std::mt19937_64 rng(11);
  std::normal_distribution<double> unit(0.0, 1.0);
  double scale_after_one_memory = 0.0;
  for (int k = 0; k < 4000; ++k) {  // 0.1 s per sample; sd 1 for 200 s, then sd 3
    const double t = k * 0.1;
    const double sd = t < 200.0 ? 1.0 : 3.0;
    Coordinates value;
    for (int a = 0; a < kGpOutputs; ++a) value(a) = sd * unit(rng);
    band.observe(t, value);
    band.record(t + 0.05, constant(0.0),
                constant(0.5));  // measurement variance at t + 0.05: 0.5 sd^2
    if (std::abs(t - 220.0) < 1e-9) scale_after_one_memory = band.variance_scale().mean();
  }
  // Exponential forgetting: after one time constant 1 + (9 - 1)(1 - 1/e) = 6.06 of the way.
  EXPECT_NEAR(scale_after_one_memory, 1.0 + 8.0 * (1.0 - std::exp(-1.0)), 0.8);
  EXPECT_NEAR(band.variance_scale().mean(), 9.0, 0.8);
}

TEST(BandCalibration, IgnoresWhatItCannotScore) {
  BandCalibrationConfig config;
  config.min_weight = 1.0;
  BandCalibration band = configured(config);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(band.variance_scale(), Coordinates::Ones()) << "no error known yet";
  band.observe(0.0, constant(0.0));
  band.record(nan, constant(0.0), constant(1.0));
  band.record(0.5, constant(nan), constant(1.0));
  band.record(0.5, constant(0.0), constant(0.0));  // no positive variance
  band.record(0.0, constant(0.0), constant(1.0));  // not after the newest measurement
  band.record(0.5, constant(0.0), constant(1.0));
  band.observe(0.6, constant(nan));
  band.observe(0.6, constant(1.0));  // a gap of 0.6 s > max_gap_s: not scored, and dropped
  EXPECT_EQ(band.scored(), 0u);
  band.record(1.0, constant(0.0), constant(1.0));
  band.observe(0.6, constant(5.0));  // not later than the previous measurement
  band.observe(0.9, constant(1.0));
  band.observe(1.1, constant(1.0));
  EXPECT_EQ(band.scored(), 1u);
  EXPECT_EQ(band.variance_scale(), Coordinates::Ones());
  EXPECT_FALSE(band.configure(BandCalibrationConfig{-1.0, 0.5, 25.0, 3.0, 0.5}));
  EXPECT_FALSE(band.configure(BandCalibrationConfig{20.0, 2.0, 1.0, 3.0, 0.5}));
  EXPECT_FALSE(band.configure(BandCalibrationConfig{20.0, 0.5, 25.0, nan, 0.5}));
  EXPECT_EQ(band.scored(), 1u) << "a refused configuration changes nothing";
}

TEST(BandCalibration, AFullQueueGivesWayAtItsEarliestTarget) {
  BandCalibrationConfig config;
  config.min_weight = 1.0;
  config.min_scale = 1e-9;
  BandCalibration band = configured(config);
  band.observe(0.0, constant(0.0));
  // kPending + 1 predictions for 0.01 .. 0.65 s; the first (a huge error) must be dropped.
  band.record(0.01, constant(100.0), constant(1.0));
  for (int i = 1; i <= BandCalibration::kPending; ++i)
    band.record(0.01 + 0.01 * i, constant(0.0), constant(1.0));
  band.observe(0.305, constant(0.0));
  EXPECT_EQ(band.scored(), 29u);  // targets 0.02 .. 0.30
  EXPECT_LT(band.variance_scale()(0), 1e-6) << "the dropped one is not scored";
}

}  // namespace
}  // namespace needle::gp
