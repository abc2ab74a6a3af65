// CLIK tracking of a known Cartesian motion (10 mm / 0.5 deg at 0.25 Hz) on top of the planned
// insertion, cycle by cycle over the whole insertion, against the desired pose computed in the
// test (tests/clik/clik_test_helpers.hpp), not by firmware/clik.
#include <gtest/gtest.h>

#include <cstdio>

#include "firmware/robot/rotation.hpp"
#include "tests/clik/clik_run.hpp"

namespace needle::clik::test {
namespace {

constexpr int kTransientCycles = 60;  // 0.3 s: the start error (up to 8 mm) decays by 0.625^k

std::size_t feed_start(const path::PlannedPath& path) {
  return first_sample_of(path, path::Phase::kDwellAtEntry);
}

TEST(ClikTracking, FollowsBreathingMotionOverTheWholeInsertion) {
  const path::PlannedPath& path = default_path();
  std::size_t expected_cycles = 0;
  const RunSummary s = run_insertion(path, SinusoidalMotion{}, parameters_for(path),
                                     kTransientCycles, expected_cycles);
  std::printf(
      "tracking: %d cycles, max |dp| %.3e m, max angle %.3e deg, max |q-q_path| %.3f deg, "
      "max |q|/q_max %.3f, max |qd|/qd_max %.3f, model residual %.2e rad, sigma_min %.3f\n",
      s.cycles, s.max_position_error_m, s.max_orientation_error_rad / kDeg,
      s.max_joint_deviation_rad / kDeg, s.max_position_ratio, s.max_velocity_ratio,
      s.max_model_residual_rad, s.smallest_singular_value);
  EXPECT_FALSE(s.any_invalid);
  EXPECT_TRUE(s.all_finite);
  EXPECT_EQ(std::size_t(s.cycles), expected_cycles);
  EXPECT_LE(s.max_position_error_m, 1e-6);
  EXPECT_LE(s.max_orientation_error_rad, 1e-4 * kDeg);
  EXPECT_FALSE(s.any_accuracy_loss);     // the planned path stays clear of the damping region
  EXPECT_LT(s.max_position_ratio, 1.0);  // reference within the joint limits
  EXPECT_LT(s.max_velocity_ratio, 1.0);
  EXPECT_LE(s.max_model_residual_rad, 1e-6);  // (q_r, qd_r, qdd_r) fit the MPC's integrator chain
}

TEST(ClikTracking, WithoutTargetMotionTheReferenceIsThePlannedPath) {
  const path::PlannedPath& path = default_path();
  SinusoidalMotion still;
  still.scale = 0.0;
  std::size_t expected_cycles = 0;
  const RunSummary s = run_insertion(path, still, parameters_for(path), 0, expected_cycles);
  EXPECT_EQ(std::size_t(s.cycles), expected_cycles);
  EXPECT_FALSE(s.any_accuracy_loss);
  std::printf("no motion: max |dp| %.3e m, max |q_r - q_path| %.3e rad\n", s.max_position_error_m,
              s.max_joint_deviation_rad);
  EXPECT_LE(s.max_position_error_m, 1e-6);
  EXPECT_LE(s.max_joint_deviation_rad, 1e-6);
}

TEST(ClikTracking, HorizonStartChainsWithoutJumpForAnUnchangedPrediction) {
  const path::PlannedPath& path = default_path();
  const RunSummary s =
      run_cycles(path, feed_start(path), 400, SinusoidalMotion{}, parameters_for(path), 0);
  std::printf("start jump, unchanged prediction: |dq0| %.2e rad, |dqd0| %.2e rad/s\n",
              s.max_start_jump_q_rad, s.max_start_jump_qd_rad_s);
  EXPECT_EQ(s.max_start_jump_q_rad, 0.0);
  // Same start point, same reference at that instant -> the same velocity to rounding.
  EXPECT_LE(s.max_start_jump_qd_rad_s, 1e-12);
}

// A new prediction that moves the target by delta at the horizon start changes qd_r,0 by about
// J+ (K delta): the jump is what the prediction changed, nothing more.
TEST(ClikTracking, HorizonStartJumpIsBoundedByThePredictionChange) {
  const path::PlannedPath& path = default_path();
  const ClikParameters p = parameters_for(path);
  const std::size_t i0 = feed_start(path) + 800;  // mid-feed
  HorizonGenerator generator(p);
  ASSERT_TRUE(generator.reset(path.samples[i0].q_rad));
  PathWindow window;
  PredictedTargetMotion prediction;
  HorizonReference reference;
  HorizonDiagnostics d;
  const SinusoidalMotion motion;
  for (int n = 0; n < 100; ++n) {
    ASSERT_TRUE(
        fill_path_window(path.samples.data(), path.samples.size(), i0 + std::size_t(n), window));
    motion.fill(n * kSamplePeriod_s, prediction);
    ASSERT_NE(generator.generate(window, prediction, reference, d), ClikStatus::kInvalidInput);
  }
  const double delta_m = 1e-4;  // the new prediction: target 0.1 mm further along x
  ASSERT_TRUE(fill_path_window(path.samples.data(), path.samples.size(), i0 + 100, window));
  motion.fill(100 * kSamplePeriod_s, prediction);
  prediction.mean.col(0).array() += delta_m;
  ASSERT_NE(generator.generate(window, prediction, reference, d), ClikStatus::kInvalidInput);
  const robot::Jacobian j =
      robot::geometric_jacobian(reference.q_rad.row(0).transpose(), p.flange_to_tool);
  const Eigen::JacobiSVD<robot::Jacobian> svd(j);
  const double pinv_norm = 1.0 / svd.singularValues()(5);
  std::printf(
      "start jump after a %.1e m prediction change: |dq0| %.2e rad, |dqd0| %.3e rad/s (bound "
      "%.3e), "
      "reference change %.2e m\n",
      delta_m, d.start_jump_q_rad, d.start_jump_qd_rad_s, pinv_norm * p.position_gain_1_s * delta_m,
      d.start_reference_change_m);
  EXPECT_EQ(d.start_jump_q_rad, 0.0);
  EXPECT_GT(d.start_jump_qd_rad_s, 0.0);
  EXPECT_LE(d.start_jump_qd_rad_s, 1.01 * pinv_norm * p.position_gain_1_s * delta_m + 1e-9);
  EXPECT_NEAR(d.start_reference_change_m, delta_m,
              1e-5);  // the reference moved by the change (+ one step of motion)
}

// Needle straight down: C of the desired ZYX angles flips between +pi and -pi while the target
// rolls about x; the reference must not notice.
TEST(ClikTracking, NeedleStraightDownAcrossTheZyxWrapHasNoJump) {
  const path::PlannedPath& path = straight_down_path();
  const ClikParameters p = parameters_for(path);
  SinusoidalMotion motion;
  motion.rotation_amplitude_rad =
      Eigen::Vector3d(0.5 * kDeg, 0.0, 0.0);  // roll about x: crosses C = +-pi
  const std::size_t first = feed_start(path);
  const std::size_t cycles = 800;  // 4 s: one full period of the roll

  int sign_changes = 0;
  double previous_c = 0.0;
  for (std::size_t n = 0; n < cycles; ++n) {
    const robot::Pose desired = expected_tip_pose(path.samples[first + n], p.goal_position_m,
                                                  motion.mean(n * kSamplePeriod_s));
    const double c = robot::euler_zyx_abc_rad(desired.rotation)(2);
    if (n > 0 && c * previous_c < 0.0 && std::abs(c) > 3.0) ++sign_changes;
    previous_c = c;
  }
  ASSERT_GT(sign_changes, 0) << "the scenario must actually cross the C = +-pi wrap";

  const RunSummary s = run_cycles(path, first, cycles, motion, p, kTransientCycles);
  double max_step_q = 0.0;
  for (std::size_t n = kTransientCycles + 1; n < s.first_points.size(); ++n)
    max_step_q =
        std::max(max_step_q, (s.first_points[n] - s.first_points[n - 1]).cwiseAbs().maxCoeff());
  std::printf(
      "straight down: %d wrap crossings, max |dp| %.3e m, max angle %.3e deg, max |q step| %.3e "
      "rad, "
      "max |qd step| %.3e rad/s\n",
      sign_changes, s.max_position_error_m, s.max_orientation_error_rad / kDeg, max_step_q,
      s.max_qd_step_rad_s);
  EXPECT_LE(s.max_position_error_m, 1e-6);
  EXPECT_LE(s.max_orientation_error_rad, 1e-4 * kDeg);
  // 0.5 deg at 0.25 Hz needs < 0.02 rad/s: a wrap-induced jump would be ~2 pi.
  EXPECT_LE(max_step_q, 0.02 * kSamplePeriod_s * 10);
  EXPECT_LE(s.max_qd_step_rad_s, 0.05);
}

}  // namespace
}  // namespace needle::clik::test
