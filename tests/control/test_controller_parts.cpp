// Parts of the control loop with known answers: the motion handed to CLIK (unit conversion,
// blend ramp whose rate is the finite-difference derivative of the mean), the path window for
// hold / forward / reverse, and the controller's configuration checks.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "firmware/control/controller.hpp"
#include "firmware/control/path_progress.hpp"
#include "firmware/control/predicted_motion.hpp"
#include "firmware/control/prediction_smoother.hpp"

namespace needle::control {
namespace {

gp::HorizonPrediction sine_prediction() {
  gp::HorizonPrediction p;
  p.mean.setZero();
  p.mean_rate.setZero();
  p.latent_variance.setZero();
  const double w = 2.0 * robot::kPi / 4.0;
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double t = k * kSamplePeriod_s;
    for (int i = 0; i < kGpOutputs; ++i) {
      p.mean(i, k) = (i + 1) * std::sin(w * t + i);  // mm or deg
      p.mean_rate(i, k) = (i + 1) * w * std::cos(w * t + i);
    }
  }
  return p;
}

TEST(PredictedMotion, ConvertsMillimetresAndDegreesToSi) {
  const gp::HorizonPrediction p = sine_prediction();
  clik::PredictedTargetMotion m;
  motion_from_prediction(p, MotionBlend{1.0, 0.0}, m);
  for (int k = 0; k < kHorizonPoints; ++k) {
    for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(m.mean(k, i), p.mean(i, k) * 1e-3);
    for (int i = 3; i < 6; ++i)
      EXPECT_NEAR(m.rate(k, i), p.mean_rate(i, k) * robot::kPi / 180.0, 1e-15);
  }
}

TEST(PredictedMotion, BlendRateIsTheDerivativeOfTheBlendedMean) {
  const gp::HorizonPrediction p = sine_prediction();
  clik::PredictedTargetMotion m;
  motion_from_prediction(p, MotionBlend{0.3, 1.0 / 0.1}, m);  // ramp reaches 1 inside the horizon
  for (int k = 1; k + 1 < kHorizonPoints; ++k) {
    const double s = 0.3 + k * kSamplePeriod_s * 10.0;
    if (std::fabs(s - 1.0) < 0.06) continue;  // the kink of the clamp
    for (int i = 0; i < 6; ++i) {
      const double fd = (m.mean(k + 1, i) - m.mean(k - 1, i)) / (2 * kSamplePeriod_s);
      EXPECT_NEAR(m.rate(k, i), fd, 2e-3 * (std::fabs(fd) + 1e-3)) << "k " << k << " i " << i;
    }
  }
  EXPECT_DOUBLE_EQ(m.mean(0, 0), 0.3 * p.mean(0, 0) * 1e-3);
}

TEST(PredictedMotion, ReactiveHoldsTheLastMeasurementWithZeroRate) {
  gp::Coordinates last;
  last << 1, 2, 3, 0.1, 0.2, 0.3;
  clik::PredictedTargetMotion m;
  motion_held(last, MotionBlend{1.0, 0.0}, m);
  for (int k = 0; k < kHorizonPoints; ++k) {
    EXPECT_DOUBLE_EQ(m.mean(k, 2), 3e-3);
    EXPECT_NEAR(m.mean(k, 5), 0.3 * robot::kPi / 180.0, 1e-15);
    EXPECT_EQ(m.rate.row(k).cwiseAbs().maxCoeff(), 0.0);
  }
}

// A sine "posterior" sampled on the horizon starting at t0, shifted by a constant jump.
gp::HorizonPrediction shifted_sine(double t0_s, double jump) {
  gp::HorizonPrediction p;
  p.latent_variance.setZero();
  const double w = 2.0 * robot::kPi / 4.0;
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double t = t0_s + k * kSamplePeriod_s;
    for (int i = 0; i < kGpOutputs; ++i) {
      p.mean(i, k) = 5.0 * std::sin(w * t + i) + jump;
      p.mean_rate(i, k) = 5.0 * w * std::cos(w * t + i);
    }
  }
  return p;
}

TEST(PredictionSmoother, PassesAnUnchangingPosteriorThrough) {
  PredictionSmoother smoother(0.03);
  for (int c = 0; c < 20; ++c) {
    gp::HorizonPrediction p = shifted_sine(c * kSamplePeriod_s, 0.0);
    const gp::HorizonPrediction raw = p;
    smoother.apply(p);
    // Only the horizon's sampling of the same function: no offset beyond rounding.
    EXPECT_LT((p.mean - raw.mean).cwiseAbs().maxCoeff(), 1e-12) << "cycle " << c;
    EXPECT_LT((p.mean_rate - raw.mean_rate).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(PredictionSmoother, TurnsAPosteriorJumpIntoAContinuousExponentialFade) {
  const double tau = 0.03, jump = 0.2;  // mm
  PredictionSmoother smoother(tau);
  gp::HorizonPrediction before = shifted_sine(0.0, 0.0);
  smoother.apply(before);
  const double continued = before.mean(0, 1);  // where the reference was heading this cycle
  for (int c = 1; c < 40; ++c) {
    gp::HorizonPrediction p = shifted_sine(c * kSamplePeriod_s, jump);  // the new posterior
    smoother.apply(p);
    const double expected_offset = -jump * std::exp(-(c - 1) * kSamplePeriod_s / tau);
    EXPECT_NEAR(smoother.offset()(0), expected_offset, 1e-12) << "cycle " << c;
    if (c == 1) {
      EXPECT_NEAR(p.mean(0, 0), continued, 1e-12) << "the reference stepped";
    }
    // Within one horizon: offset e^{-k Ts/tau}, and the rate is the mean's derivative.
    for (int k = 1; k + 1 < kHorizonPoints; ++k) {
      const double fd = (p.mean(2, k + 1) - p.mean(2, k - 1)) / (2 * kSamplePeriod_s);
      EXPECT_NEAR(p.mean_rate(2, k), fd, 0.02 * std::fabs(jump / tau) + 0.01);
    }
  }
}

TEST(PredictionSmoother, OffSwitchAndNonFiniteInputLeaveNoTrace) {
  PredictionSmoother off(0.0);
  gp::HorizonPrediction p = shifted_sine(0.0, 0.0);
  const gp::HorizonPrediction raw = p;
  off.apply(p);
  EXPECT_EQ((p.mean - raw.mean).cwiseAbs().maxCoeff(), 0.0);

  PredictionSmoother on(0.03);
  gp::HorizonPrediction bad = shifted_sine(0.0, 0.0);
  bad.mean(0, 1) = std::nan("");
  on.apply(bad);  // the NaN point 1 is not carried
  gp::HorizonPrediction next = shifted_sine(kSamplePeriod_s, 1.0);
  on.apply(next);
  EXPECT_TRUE(next.mean.allFinite());
  EXPECT_EQ(on.offset().cwiseAbs().maxCoeff(), 0.0);
}

std::vector<clik::PathSample> ramp_path(int n) {
  std::vector<clik::PathSample> path(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    clik::PathSample& s = path[static_cast<std::size_t>(i)];
    s.q_rad = robot::JointVector::Constant(0.001 * i);
    s.qd_rad_s = robot::JointVector::Constant(0.2);
    s.qdd_rad_s2 = robot::JointVector::Constant(0.5);
    s.tool_position_m = Eigen::Vector3d(0.001 * i, 0, 0);
    s.tool_rotation.setIdentity();
    s.tool_velocity_m_s = Eigen::Vector3d(0.2, 0, 0);
    s.tool_angular_velocity_rad_s.setZero();
  }
  return path;
}

TEST(PathProgress, HoldForwardAndReverse) {
  const std::vector<clik::PathSample> path = ramp_path(100);
  PathProgress progress;
  ASSERT_TRUE(progress.configure(path.data(), path.size()));
  clik::PathWindow w;
  progress.step(PathMotion::kHold, w);
  EXPECT_EQ(progress.index(), 0u);
  EXPECT_EQ(w[30].q_rad(0), 0.0);
  EXPECT_EQ(w[5].qd_rad_s.norm(), 0.0);
  for (int i = 0; i < 50; ++i) progress.step(PathMotion::kForward, w);
  EXPECT_EQ(progress.index(), 50u);
  EXPECT_DOUBLE_EQ(w[10].q_rad(3), 0.001 * 60);
  EXPECT_DOUBLE_EQ(w[10].qd_rad_s(3), 0.2);
  progress.step(PathMotion::kReverse, w);
  EXPECT_EQ(progress.index(), 49u);
  EXPECT_DOUBLE_EQ(w[9].q_rad(0), 0.001 * 40);  // earlier samples ahead in time
  EXPECT_DOUBLE_EQ(w[9].qd_rad_s(0), -0.2);     // velocity negated
  EXPECT_DOUBLE_EQ(w[9].qdd_rad_s2(0), 0.5);    // acceleration even in time
  EXPECT_DOUBLE_EQ(w[9].tool_velocity_m_s.x(), -0.2);
  for (int i = 0; i < 200; ++i) progress.step(PathMotion::kForward, w);
  EXPECT_EQ(progress.index(), 99u);  // clamped at the end
}

TEST(ControllerConfiguration, RejectsMissingPathBadIndicesAndDelay) {
  static Controller controller;  // ~1 MB: static, never on the stack
  const std::vector<clik::PathSample> path = ramp_path(100);
  ControllerConfig c;
  EXPECT_EQ(controller.configure(c), ConfigError::kNoPath);
  c.path = path.data();
  c.path_samples = path.size();
  c.insertion_start_index = 60;
  c.insertion_end_index = 50;
  EXPECT_EQ(controller.configure(c), ConfigError::kPathIndices);
  c.insertion_end_index = 150;
  EXPECT_EQ(controller.configure(c), ConfigError::kPathIndices);
  c.insertion_end_index = 90;
  c.actuation_delay_cycles = 2;
  EXPECT_EQ(controller.configure(c), ConfigError::kDelay);
  c.actuation_delay_cycles = 1;
  c.disturbance_observer_gain = std::nan("");
  EXPECT_EQ(controller.configure(c), ConfigError::kTuning);
  c.disturbance_observer_gain = 0.2;
  c.reference_smoothing_s = -0.01;
  EXPECT_EQ(controller.configure(c), ConfigError::kTuning);
  c.reference_smoothing_s = 0.03;
  c.band.max_scale = 0.1;  // below min_scale
  EXPECT_EQ(controller.configure(c), ConfigError::kTuning);
  c.band.max_scale = 25.0;
  c.band.memory_s = std::nan("");
  EXPECT_EQ(controller.configure(c), ConfigError::kTuning);
  c.band.memory_s = 20.0;
  c.mpc_solver = static_cast<mpc::MpcSolver>(2);  // corrupt configuration data
  EXPECT_EQ(controller.configure(c), ConfigError::kMpcSolver);
  EXPECT_STRNE(describe(ConfigError::kMpcSolver), "unknown");
  EXPECT_FALSE(controller.configured());
}

}  // namespace
}  // namespace needle::control
