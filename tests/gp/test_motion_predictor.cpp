// The six-axis predictor: pose coordinates (rotation vector of the relative rotation, safe at
// the +-180 deg wrap of KUKA's C), sample validation, the window policy, and the innovation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "firmware/gp/motion_predictor.hpp"

namespace needle::gp {
namespace {

MotionPredictorConfig test_config() {
  MotionPredictorConfig config;
  for (auto& h : config.axes) h = {30.0, 12.0, 1.3, 4.1, 0.02};
  config.window_samples = 60;
  config.min_spacing_s = 0.030;
  config.goal.position_mm = Eigen::Vector3d(400.0, -20.0, 300.0);
  config.goal.abc_deg = Eigen::Vector3d(30.0, 0.0, 180.0);  // needle pointing down: C at the wrap
  return config;
}

TEST(PoseCoordinates, RotationVectorIsContinuousAcrossTheEulerWrap) {
  TrackedPose goal;
  goal.abc_deg = Eigen::Vector3d(0.0, 0.0, 180.0);
  TrackedPose pose;
  pose.abc_deg =
      Eigen::Vector3d(0.0, 0.0, -179.5);  // 0.5 deg past the wrap: Rx(-179.5) Rx(180)^T = Rx(0.5)
  Coordinates c = relative_coordinates(goal, pose);
  EXPECT_NEAR(c(3), 0.5, 1e-12);
  EXPECT_NEAR(c(4), 0.0, 1e-12);
  EXPECT_NEAR(c(5), 0.0, 1e-12);
  pose.abc_deg = Eigen::Vector3d(0.0, 0.0, 179.5);
  c = relative_coordinates(goal, pose);
  EXPECT_NEAR(c(3), -0.5, 1e-12);
  // A pure A (yaw) offset is a rotation about world z.
  goal.abc_deg = Eigen::Vector3d(10.0, 0.0, 0.0);
  pose.abc_deg = Eigen::Vector3d(12.5, 0.0, 0.0);
  c = relative_coordinates(goal, pose);
  EXPECT_NEAR(c(5), 2.5, 1e-12);
  EXPECT_NEAR(c.segment<2>(3).norm(), 0.0, 1e-12);
}

TEST(PoseCoordinates, AbcAndCoordinatesRoundTrip) {
  const Eigen::Vector3d abc(-37.0, 21.0, 178.0);
  EXPECT_LE((abc_deg_from_rotation(rotation_from_abc_deg(abc)) - abc).norm(), 1e-10);
  // R = Rz(A) Ry(B) Rx(C) maps x to (cosA cosB, sinA cosB, -sinB).
  const Eigen::Vector3d x_image = rotation_from_abc_deg(abc).col(0);
  const double a = -37.0 * M_PI / 180.0, b = 21.0 * M_PI / 180.0;
  EXPECT_LE((x_image -
             Eigen::Vector3d(std::cos(a) * std::cos(b), std::sin(a) * std::cos(b), -std::sin(b)))
                .norm(),
            1e-12);

  TrackedPose goal;
  goal.position_mm = Eigen::Vector3d(1.0, 2.0, 3.0);
  goal.abc_deg = Eigen::Vector3d(90.0, -10.0, -179.9);
  Coordinates c;
  c << 3.0, -2.0, 7.5, 1.2, -0.7, 2.1;
  const Coordinates back = relative_coordinates(goal, pose_from_coordinates(goal, c));
  EXPECT_LE((back - c).norm(), 1e-10);
}

TEST(MotionPredictor, RejectsInvalidSamplesAndConfigurations) {
  auto p = std::make_unique<MotionPredictor>();
  TrackerSample s;
  s.valid = true;
  EXPECT_EQ(p->add_sample(s), SampleVerdict::kNotConfigured);

  MotionPredictorConfig bad = test_config();
  bad.axes[4].period_s = -1.0;
  const PredictorConfigResult r = p->configure(bad);
  EXPECT_EQ(r.error, PredictorConfigError::kAxisHyperparameters);
  EXPECT_EQ(r.axis, 4);
  EXPECT_EQ(r.hyperparameter_error, HyperparameterError::kPeriodOutOfRange);
  bad = test_config();
  bad.window_samples = kGpWindow + 1;
  EXPECT_EQ(p->configure(bad).error, PredictorConfigError::kWindowSize);
  bad = test_config();
  bad.min_spacing_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(p->configure(bad).error, PredictorConfigError::kSpacing);
  bad = test_config();
  bad.goal.abc_deg(1) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(p->configure(bad).error, PredictorConfigError::kGoal);

  const MotionPredictorConfig config = test_config();
  ASSERT_TRUE(p->configure(config).ok());
  s.t_s = 1.0;
  s.position_mm = config.goal.position_mm + Eigen::Vector3d(1.0, 0.0, 0.0);
  s.abc_deg = Eigen::Vector3d(30.0, 0.0, -179.0);
  s.valid = false;
  EXPECT_EQ(p->add_sample(s), SampleVerdict::kFlaggedInvalid);
  s.valid = true;
  s.position_mm(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(p->add_sample(s), SampleVerdict::kNotFinite);
  s.position_mm = config.goal.position_mm + Eigen::Vector3d(0.0, 150.0, 0.0);
  EXPECT_EQ(p->add_sample(s), SampleVerdict::kOutOfRange);
  s.position_mm = config.goal.position_mm;
  s.abc_deg = Eigen::Vector3d(30.0, 60.0, 180.0);
  EXPECT_EQ(p->add_sample(s), SampleVerdict::kOutOfRange);
  s.abc_deg = Eigen::Vector3d(30.0, 0.0, -179.0);
  EXPECT_EQ(p->add_sample(s), SampleVerdict::kAccepted);
  EXPECT_EQ(p->add_sample(s), SampleVerdict::kNotIncreasing);
  s.t_s = 0.5;
  EXPECT_EQ(p->add_sample(s), SampleVerdict::kNotIncreasing);
  EXPECT_EQ(p->counters().accepted, 1u);
  EXPECT_EQ(p->window_size(), 1);
  // C from 180 to -179 deg is +1 deg about the goal's x axis, which A = 30 deg turns in the world.
  EXPECT_NEAR(p->axis(3).value(0), std::cos(M_PI / 6.0), 1e-12);
  EXPECT_NEAR(p->axis(4).value(0), std::sin(M_PI / 6.0), 1e-12);
  EXPECT_NEAR(p->axis(5).value(0), 0.0, 1e-12);
}

double breathing_mm(double t) { return -10.0 * std::pow(std::cos(M_PI * t / 4.1 + 0.3), 4); }

// The window policy, re-implemented here: a sample within min_spacing_s of the first sample of
// the newest bin joins it (the entry is the mean of time, value and stamp), otherwise it opens a
// new bin.
TEST(MotionPredictor, WindowAveragesTheSamplesOfEachBin) {
  auto p = std::make_unique<MotionPredictor>();
  const MotionPredictorConfig config = test_config();
  ASSERT_TRUE(p->configure(config).ok());
  Coordinates c = Coordinates::Zero();
  std::vector<double> bin_t, bin_y;
  int samples = 0;
  for (int i = 0; i < 1000; ++i) {
    const double t = i / 60.0 + 0.001 * std::sin(7.0 * i);  // 60 Hz with jitter
    if (i % 37 == 5) continue;                              // dropouts
    c(2) = breathing_mm(t);
    ASSERT_EQ(p->add_coordinates(t, c), SampleVerdict::kAccepted);
    ++samples;
    if (bin_t.empty() || t - bin_t.front() >= config.min_spacing_s) {
      bin_t.clear();
      bin_y.clear();
    }
    bin_t.push_back(t);
    bin_y.push_back(c(2));
    const SlidingWindowGp& gp = p->axis(2);
    const int newest = gp.size() - 1;
    double mean_t = 0.0, mean_y = 0.0;
    for (std::size_t j = 0; j < bin_t.size(); ++j) {
      mean_t += bin_t[j] / bin_t.size();
      mean_y += bin_y[j] / bin_y.size();
    }
    ASSERT_EQ(gp.count(newest), static_cast<int>(bin_t.size()))
        << "every sample lands in the newest bin";
    ASSERT_NEAR(gp.time_s(newest), mean_t, 1e-12);
    ASSERT_NEAR(gp.stamp_s(newest), mean_t, 1e-12);
    ASSERT_NEAR(gp.value(newest), mean_y, 1e-12);
    ASSERT_DOUBLE_EQ(gp.noise_variance(newest), config.axes[2].noise_variance / gp.count(newest));
    for (int j = 1; j < gp.size(); ++j) ASSERT_GT(gp.time_s(j), gp.time_s(j - 1));
  }
  EXPECT_TRUE(p->ready());
  const SlidingWindowGp& gp = p->axis(2);
  EXPECT_EQ(gp.size(), config.window_samples);
  int held = 0, pairs = 0;
  for (int j = 0; j < gp.size(); ++j) {
    held += gp.count(j);
    pairs += gp.count(j) == 2 ? 1 : 0;
  }
  EXPECT_GT(pairs, gp.size() * 3 / 4) << "60 Hz into 30 ms bins: mostly two samples per bin";
  EXPECT_LE(held, samples);
  // First samples of consecutive bins are >= min_spacing_s apart, so the bins' mean times span at
  // least (n - 2) spacings.
  EXPECT_GE(gp.time_s(gp.size() - 1) - gp.time_s(0),
            (config.window_samples - 2) * config.min_spacing_s);
}

TEST(MotionPredictor, InnovationIsTheStandardisedOneStepResidual) {
  auto p = std::make_unique<MotionPredictor>();
  const MotionPredictorConfig config = test_config();
  ASSERT_TRUE(p->configure(config).ok());
  Coordinates c = Coordinates::Zero();
  for (int i = 0; i < 300; ++i) {
    const double t = i / 60.0;
    c(0) = breathing_mm(t);
    c(4) = 0.3 * std::sin(t);
    ASSERT_EQ(p->add_coordinates(t, c), SampleVerdict::kAccepted);
  }
  // Independent path: the posterior at the next time stamp, from predict().
  const double t_next = 300 / 60.0 + 0.004;
  c(0) = breathing_mm(t_next) + 0.25;  // a 0.25 mm surprise
  c(4) = 0.3 * std::sin(t_next);
  AxisPrediction before;
  p->axis(0).predict(t_next, 0.005, 1, variance_at(0), before);
  const double sn2 = config.axes[0].noise_variance;
  const double expected = (c(0) - before.mean(0)) / std::sqrt(before.latent_variance(0) + sn2);
  ASSERT_EQ(p->add_coordinates(t_next, c), SampleVerdict::kAccepted);
  ASSERT_TRUE(p->has_innovation());
  EXPECT_NEAR(p->last_innovation()(0), expected, 1e-9 * (1.0 + std::abs(expected)));
  EXPECT_GT(p->last_innovation()(0), 1.0) << "0.25 mm against 0.14 mm noise sd";
  EXPECT_LT(std::abs(p->last_innovation()(4)), 1.0);
}

TEST(MotionPredictor, HorizonRowsAreTheAxisPredictions) {
  auto p = std::make_unique<MotionPredictor>();
  ASSERT_TRUE(p->configure(test_config()).ok());
  Coordinates c;
  for (int i = 0; i < 200; ++i) {
    const double t = i / 60.0;
    c << breathing_mm(t), 0.5 * breathing_mm(t + 0.2), 2.0, 0.1 * t, 0.0, -0.2;
    ASSERT_EQ(p->add_coordinates(t, c), SampleVerdict::kAccepted);
  }
  auto horizon = std::make_unique<HorizonPrediction>();
  const double t_first = p->newest_sample_time_s() + 0.015;
  p->predict_horizon(t_first, *horizon);
  for (int axis = 0; axis < kGpOutputs; ++axis) {
    AxisPrediction a;
    p->axis(axis).predict(t_first, kSamplePeriod_s, kHorizonPoints, kVarianceFirstAndLast, a);
    for (int k = 0; k < kHorizonPoints; ++k) {
      // Cubic Hermite between exact knots 50 ms apart (test_hermite_horizon.cpp bounds it).
      const double tolerance = 1e-5;
      EXPECT_NEAR(horizon->mean(axis, k), a.mean(k), tolerance) << k;
      EXPECT_NEAR(horizon->mean_rate(axis, k), a.mean_rate(k), 1e3 * tolerance) << k;
    }
    EXPECT_GT(horizon->latent_variance(axis, 0), 0.0);
    EXPECT_GT(horizon->latent_variance(axis, kHorizonPoints - 1), horizon->latent_variance(axis, 0))
        << "uncertainty grows along the horizon";
    EXPECT_TRUE(std::isnan(horizon->latent_variance(axis, 15)));
  }
  EXPECT_NEAR(horizon->mean(2, 0), 2.0, 1e-6) << "a constant axis predicts its constant";
}

}  // namespace
}  // namespace needle::gp

namespace needle::gp {
namespace {

// With the phase clock on, the GPs see phase time; the predictor's output is still a function of
// tracker time: its rate is the time derivative of its mean (central differences), and the
// window's stamps are the clock's phase times.
TEST(MotionPredictor, PhaseClockKeepsMeanAndRateConsistentInTrackerTime) {
  auto p = std::make_unique<MotionPredictor>();
  MotionPredictorConfig config = test_config();
  config.phase_clock.reference_period_s = 4.1;
  config.phase_clock.reference_axis = 0;
  config.phase_clock.min_hysteresis = 0.5;
  config.interpolate_horizon = false;
  ASSERT_TRUE(p->configure(config).ok());
  Coordinates c;
  const double true_period = 3.7;
  double t = 0.0;
  for (int i = 0; i < 60 * 30; ++i) {
    t = i / 60.0;
    const double x = -10.0 * std::pow(std::cos(M_PI * t / true_period), 4);
    c << x, 0.3 * x, 2.0, 0.0, 0.05 * x, 0.0;
    ASSERT_EQ(p->add_coordinates(t, c), SampleVerdict::kAccepted);
  }
  EXPECT_NEAR(p->phase_clock().period_estimate_s(), true_period, 0.02);
  EXPECT_EQ(p->newest_sample_time_s(), t) << "tracker time, not phase time";
  const SlidingWindowGp& gp = p->axis(0);
  // The newest bin holds the last count samples: its stamp is their mean tracker time, its time
  // the clock's phase time of that instant.
  const int newest = gp.size() - 1;
  double mean_stamp = 0.0;
  for (int j = 0; j < gp.count(newest); ++j)
    mean_stamp += (60 * 30 - 1 - j) / 60.0 / gp.count(newest);
  EXPECT_NEAR(gp.stamp_s(newest), mean_stamp, 1e-12)
      << "the window keeps each bin's tracker time too";
  EXPECT_NEAR(gp.time_s(newest), p->phase_clock().phase_time(mean_stamp), 1e-6);

  auto a = std::make_unique<HorizonPrediction>();
  auto b = std::make_unique<HorizonPrediction>();
  auto m = std::make_unique<HorizonPrediction>();
  const double t_first = t + 0.015, h = 1e-5;
  p->predict_horizon(t_first, *m);
  p->predict_horizon(t_first + h, *a);
  p->predict_horizon(t_first - h, *b);
  EXPECT_EQ(m->t_first_s, t_first);
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < kHorizonPoints; k += 5) {
      const double fd = (a->mean(axis, k) - b->mean(axis, k)) / (2.0 * h);
      EXPECT_NEAR(m->mean_rate(axis, k), fd, 1e-5 * (1.0 + std::abs(fd))) << axis << " " << k;
    }
  }
}

// What the clock is for: breathing at 3.7 s seen by a kernel fitted for 4.1 s. With the clock the
// window is re-timed to 4.1 s breaths and the 150 ms prediction is far better than without.
TEST(MotionPredictor, PhaseClockCorrectsAPeriodMismatch) {
  const double true_period = 3.7;
  auto truth = [&](double t) { return -10.0 * std::pow(std::cos(M_PI * t / true_period), 4); };
  double rms[2] = {0.0, 0.0};
  for (int with_clock = 0; with_clock < 2; ++with_clock) {
    auto p = std::make_unique<MotionPredictor>();
    MotionPredictorConfig config = test_config();
    for (auto& h : config.axes) h = {40.0, 15.0, 2.2, 4.1, 0.01};  // as fitted on such breathing
    config.window_samples = 200;
    if (with_clock == 1) {
      config.phase_clock.reference_period_s = 4.1;
      config.phase_clock.min_hysteresis = 0.5;
    }
    ASSERT_TRUE(p->configure(config).ok());
    auto horizon = std::make_unique<HorizonPrediction>();
    std::mt19937_64 rng(11);
    std::normal_distribution<double> noise(0.0, 0.1);
    double sum = 0.0;
    int count = 0;
    for (int i = 0; i < 60 * 40; ++i) {
      const double t = i / 60.0;
      Coordinates c;
      c << truth(t) + noise(rng), 0.0, 0.0, 0.0, 0.0, 0.0;
      ASSERT_EQ(p->add_coordinates(t, c), SampleVerdict::kAccepted);
      if (t < 20.0) continue;
      p->predict_horizon(t, *horizon);
      const double e = horizon->mean(0, 30) - truth(t + 30 * kSamplePeriod_s);
      sum += e * e;
      ++count;
    }
    rms[with_clock] = std::sqrt(sum / count);
  }
  std::printf(
      "150 ms rms error, kernel period 4.1 s, breathing 3.7 s: %.4f mm without clock, %.4f mm "
      "with\n",
      rms[0], rms[1]);
  EXPECT_LT(rms[1], 0.1);
  EXPECT_LT(rms[1], 0.5 * rms[0]);
}

}  // namespace
}  // namespace needle::gp
