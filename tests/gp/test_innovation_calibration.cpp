// The innovation calibration (firmware/gp/innovation_calibration.hpp) against innovations of
// known distribution: the scale is the forgotten mean of the clipped z^2, with the time constant
// it is configured with, clamped to [1, max_scale], and every input it cannot use is ignored.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "firmware/gp/innovation_calibration.hpp"

namespace needle::gp {
namespace {

constexpr double kRate_Hz = 60.0;

InnovationCalibration configured(InnovationCalibrationConfig config = {}) {
  InnovationCalibration calibration;
  EXPECT_TRUE(calibration.configure(config));
  return calibration;
}

// E[min(z^2, a^2)] for z ~ N(0, sigma^2): sigma^2 [(2 Phi(u) - 1) - 2 u phi(u)] + 2 a^2 (1 -
// Phi(u)) with u = a / sigma.
double clipped_second_moment(double sigma, double a) {
  const double u = a / sigma;
  const double phi = std::exp(-0.5 * u * u) / std::sqrt(2.0 * M_PI);
  const double upper_tail = 0.5 * std::erfc(u / std::sqrt(2.0));
  return sigma * sigma * ((1.0 - 2.0 * upper_tail) - 2.0 * u * phi) + 2.0 * a * a * upper_tail;
}

TEST(InnovationCalibration, ScaleIsTheClippedMeanSquareOfKnownSd) {
  // sd 1.5 on x..rx (inside the clamp), 3 on ry (clamped at 2), 0.5 on rz (clamped at 1).
  InnovationCalibration calibration = configured();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> unit(0.0, 1.0);
  const double sd[kGpOutputs] = {1.5, 1.5, 1.5, 1.5, 3.0, 0.5};
  for (int k = 0; k < 60 * 600; ++k) {  // 600 s, 30 time constants
    Coordinates z;
    for (int a = 0; a < kGpOutputs; ++a) z(a) = sd[a] * unit(rng);
    calibration.observe(k / kRate_Hz, z);
  }
  const double expected = std::sqrt(clipped_second_moment(1.5, 4.0));  // 1.488
  // A forgotten mean over ~1200 samples (20 s at 60 Hz): the scale to ~4 %, its sqrt to ~2 %.
  for (int a = 0; a < 4; ++a) EXPECT_NEAR(calibration.sd_scale()(a), expected, 0.04) << a;
  EXPECT_DOUBLE_EQ(calibration.sd_scale()(4), 2.0) << "mean z^2 ~7.2 clamped to max_scale 4";
  EXPECT_DOUBLE_EQ(calibration.sd_scale()(5), 1.0) << "never narrower than the model";
}

TEST(InnovationCalibration, ForgetsWithItsTimeConstant) {
  // Constant innovations: z = 1.8 for 100 s (weight at its steady state), then z = 1.2 for
  // exactly one memory. The sums are geometric series of d = exp(-dt / memory).
  InnovationCalibrationConfig config;
  InnovationCalibration calibration = configured(config);
  const double dt = 1.0 / kRate_Hz;
  int k = 0;
  for (; k < 6000; ++k) calibration.observe(k * dt, Coordinates::Constant(1.8));
  EXPECT_NEAR(calibration.sd_scale()(0), 1.8, 1e-12);
  const int m = static_cast<int>(std::lround(config.memory_s / dt));
  for (int j = 0; j < m; ++j, ++k) calibration.observe(k * dt, Coordinates::Constant(1.2));
  const double d = std::exp(-dt / config.memory_s);
  const double old_weight = (1.0 - std::pow(d, 6000)) / (1.0 - d) * std::pow(d, m);
  const double new_weight = (1.0 - std::pow(d, m)) / (1.0 - d);
  const double scale =
      (1.8 * 1.8 * old_weight + 1.2 * 1.2 * new_weight) / (old_weight + new_weight);
  EXPECT_NEAR(calibration.sd_scale()(0), std::sqrt(scale), 1e-9);
  EXPECT_NEAR(calibration.weight(), old_weight + new_weight, 1e-6);
}

TEST(InnovationCalibration, ABurstCannotOpenTheGate) {
  // 60 s of z = 1.5, then a cough that the gate let through: 20 samples at z = 100. Each counts
  // as max_z2 = 16 only, so the sd scale moves by a few percent, not to its clamp.
  InnovationCalibration calibration = configured();
  int k = 0;
  for (; k < 3600; ++k) calibration.observe(k / kRate_Hz, Coordinates::Constant(1.5));
  for (int j = 0; j < 20; ++j, ++k) calibration.observe(k / kRate_Hz, Coordinates::Constant(100.0));
  const double w = calibration.weight();
  EXPECT_NEAR(calibration.sd_scale()(0), std::sqrt((2.25 * (w - 20) + 16.0 * 20) / w), 0.01);
  EXPECT_LT(calibration.sd_scale()(0), 1.6);
}

TEST(InnovationCalibration, StaysAtOneUntilEnoughSamples) {
  InnovationCalibrationConfig config;
  config.min_weight = 9.5;
  InnovationCalibration calibration = configured(config);
  // Samples 0.1 ms apart: forgetting is negligible (5e-6 per step), the weight counts samples.
  for (int k = 0; k < 9; ++k) calibration.observe(1e-4 * k, Coordinates::Constant(1.9));
  EXPECT_DOUBLE_EQ(calibration.sd_scale()(0), 1.0);
  calibration.observe(1e-3, Coordinates::Constant(1.9));
  EXPECT_NEAR(calibration.sd_scale()(0), 1.9, 1e-5);
}

TEST(InnovationCalibration, IgnoresWhatItCannotUseAndRefusesBadSettings) {
  InnovationCalibrationConfig config;
  config.min_weight = 1.0;
  InnovationCalibration calibration = configured(config);
  calibration.observe(1.0, Coordinates::Constant(1.5));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Coordinates bad = Coordinates::Constant(1.5);
  bad(2) = nan;
  calibration.observe(2.0, bad);                         // a NaN innovation
  calibration.observe(nan, Coordinates::Constant(2.0));  // a NaN time
  calibration.observe(1.0, Coordinates::Constant(2.0));  // not later than the previous one
  calibration.observe(0.5, Coordinates::Constant(2.0));
  EXPECT_DOUBLE_EQ(calibration.weight(), 1.0);
  EXPECT_DOUBLE_EQ(calibration.sd_scale()(2), 1.5);

  InnovationCalibrationConfig c;
  c.memory_s = 0.0;
  EXPECT_FALSE(calibration.configure(c));
  c = {};
  c.max_scale = 0.9;  // would narrow the model's sd
  EXPECT_FALSE(InnovationCalibration::valid(c));
  c = {};
  c.max_z2 = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(InnovationCalibration::valid(c));
  c = {};
  c.min_weight = -1.0;
  EXPECT_FALSE(InnovationCalibration::valid(c));
  EXPECT_DOUBLE_EQ(calibration.sd_scale()(2), 1.5) << "a refused configuration changes nothing";
  calibration.reset();
  EXPECT_DOUBLE_EQ(calibration.sd_scale()(2), 1.0);
  EXPECT_DOUBLE_EQ(calibration.weight(), 0.0);
}

}  // namespace
}  // namespace needle::gp
