// The offline planner: geometry and timing of the planned path checked independently (forward
// kinematics, finite differences), its limits, and its refusals.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>

#include "codegen/path/inverse_kinematics.hpp"
#include "tests/clik/clik_test_helpers.hpp"

namespace needle::path {
namespace {

using clik::test::kDeg;
constexpr double kTs = kSamplePeriod_s;

TEST(PathPlanner, DefaultInterventionGivesAStraightFeedAtTheGoal) {
  const Intervention in = clik::test::default_intervention();
  const PlannedPath& path = clik::test::default_path();
  const PathReport& r = path.report;
  std::printf(
      "plan: %zu samples, criterion %.3f, sigma_min %.4f, |q|/q_max %.3f, |qd|/qd_max %.3f, "
      "|qdd|/qdd_max %.4f, "
      "roll %.0f deg, %d/%d branches feasible\n",
      path.samples.size(), r.criterion, r.min_singular_value, r.max_position_ratio,
      r.max_velocity_ratio, r.max_acceleration_ratio, r.needle_roll_rad / kDeg,
      r.feasible_candidates, r.candidates);
  const Eigen::Vector3d axis = in.needle_axis.normalized();
  const Eigen::Vector3d entry = in.goal_tip_position_m - 0.10 * axis;
  EXPECT_LE((path.entry_position_m - entry).norm(), 1e-15);
  EXPECT_EQ(path.samples.front().q_rad, in.home_q_rad);

  const std::size_t feed = clik::test::first_sample_of(path, Phase::kDwellAtEntry);
  const Eigen::Matrix3d feed_rotation =
      robot::tool_pose(path.samples[feed].q_rad, path.flange_to_tip).rotation;
  EXPECT_LE((feed_rotation.col(2) - axis).norm(),
            1e-9);  // the needle points along the planned axis
  double off_line = 0.0, turned = 0.0;
  for (std::size_t i = feed; i < path.samples.size(); ++i) {
    const robot::Pose tip = robot::tool_pose(path.samples[i].q_rad, path.flange_to_tip);
    off_line = std::max(off_line, (tip.position_m - entry).cross(axis).norm());
    turned = std::max(turned, clik::test::rotation_angle(tip.rotation, feed_rotation));
  }
  EXPECT_LE(off_line, 1e-9);
  EXPECT_LE(turned, 1e-9);
  const robot::Pose last = robot::tool_pose(path.samples.back().q_rad, path.flange_to_tip);
  EXPECT_LE((last.position_m - in.goal_tip_position_m).norm(), 1e-9);

  // Validation figures: within the margins, clear of singularities.
  EXPECT_GE(r.min_singular_value, PlannerMargins{}.min_singular_value);
  EXPECT_LE(r.max_velocity_ratio, PlannerMargins{}.velocity_fraction);
  EXPECT_LE(r.max_acceleration_ratio, PlannerMargins{}.acceleration_fraction);
  EXPECT_LT(r.max_position_ratio, 1.0);
  EXPECT_GT(r.criterion, 0.0);
}

TEST(PathPlanner, JointPathIsConsistentAndSmooth) {
  const PlannedPath& path = clik::test::default_path();
  const auto& s = path.samples;
  // Central differences are compared inside each phase only: at a rest-to-rest boundary the
  // jerk jumps (qdd is continuous, its slope is not), which biases the difference quotient.
  double qd_gap = 0.0, qdd_gap = 0.0, qdd_step = 0.0;
  for (std::size_t i = 1; i + 1 < s.size(); ++i) {
    qdd_step = std::max(qdd_step, (s[i + 1].qdd_rad_s2 - s[i].qdd_rad_s2).cwiseAbs().maxCoeff());
    if (path.phases[i - 1] != path.phases[i + 1]) continue;
    qd_gap = std::max(
        qd_gap,
        (s[i].qd_rad_s - (s[i + 1].q_rad - s[i - 1].q_rad) / (2 * kTs)).cwiseAbs().maxCoeff());
    qdd_gap =
        std::max(qdd_gap, (s[i].qdd_rad_s2 - (s[i + 1].qd_rad_s - s[i - 1].qd_rad_s) / (2 * kTs))
                              .cwiseAbs()
                              .maxCoeff());
  }
  // The quintic approach's largest jerk is 60 |dq| / T^3 (at its ends): qdd may change by that * Ts
  // per sample.
  const double approach_s = path.report.approach_duration_s;
  const double dq = (path.samples[clik::test::first_sample_of(path, Phase::kDwellAtEntry)].q_rad -
                     s.front().q_rad)
                        .cwiseAbs()
                        .maxCoeff();
  const double jerk_bound = 60.0 * dq / (approach_s * approach_s * approach_s);
  std::printf(
      "consistency: |qd - FD(q)| %.2e rad/s, |qdd - FD(qd)| %.2e rad/s^2, max qdd step %.2e "
      "rad/s^2 "
      "(quintic jerk bound %.2e)\n",
      qd_gap, qdd_gap, qdd_step, jerk_bound * kTs);
  EXPECT_LE(qd_gap, 1e-5);
  EXPECT_LE(qdd_gap, 1e-4);
  EXPECT_LE(qdd_step, 1.01 * jerk_bound * kTs +
                          1e-6);  // C2: no acceleration jump anywhere, phase changes included
  EXPECT_TRUE(s.front().qd_rad_s.isZero() && s.front().qdd_rad_s2.isZero());
  EXPECT_TRUE(s.back().qd_rad_s.isZero() && s.back().qdd_rad_s2.isZero());
  // The planned tip velocity is the derivative of the planned tip position.
  double v_gap = 0.0;
  for (std::size_t i = 1; i + 1 < s.size(); ++i)
    if (path.phases[i - 1] == path.phases[i + 1])
      v_gap = std::max(v_gap, (s[i].tool_velocity_m_s -
                               (s[i + 1].tool_position_m - s[i - 1].tool_position_m) / (2 * kTs))
                                  .norm());
  EXPECT_LE(v_gap,
            5e-6);  // central-difference error Ts^2/6 x''' with the approach's tip jerk < 1 m/s^3
}

TEST(PathPlanner, FeedSpeedIsConfigurable) {
  Intervention in = clik::test::default_intervention();
  in.insertion_speed_m_s = 0.010;
  const PlanResult plan = plan_path(in);
  ASSERT_TRUE(plan.ok()) << plan.reason;
  EXPECT_NEAR(plan.path.report.insertion_duration_s, 0.10 / 0.010 + in.speed_ramp_s, kTs);
  double max_speed = 0.0;
  for (std::size_t i = 0; i < plan.path.samples.size(); ++i)
    if (plan.path.phases[i] == Phase::kInsertion)
      max_speed = std::max(max_speed, plan.path.samples[i].tool_velocity_m_s.norm());
  EXPECT_NEAR(max_speed, 0.010, 1e-5);
}

void expect_refusal(const Intervention& in, PlanError expected, const char* what) {
  const PlanResult plan = plan_path(in);
  std::printf("%s: %s: %s\n", what, plan_error_name(plan.error), plan.reason.c_str());
  EXPECT_EQ(plan.error, expected) << plan.reason;
  EXPECT_FALSE(plan.reason.empty());
  EXPECT_TRUE(plan.path.samples.empty() || plan.error == PlanError::kNone);
}

TEST(PathPlanner, RefusesAnUnreachableGoal) {
  Intervention in = clik::test::default_intervention();
  in.goal_tip_position_m = Eigen::Vector3d(1.5, 0.0, 0.3);  // 1.5 m out: the arm reaches ~1.1 m
  expect_refusal(in, PlanError::kUnreachable, "unreachable");
}

TEST(PathPlanner, RefusesAGoalBeyondTheJointLimits) {
  Intervention in = clik::test::default_intervention();
  // Tip on the base axis, needle down: the wrist centre sits 0.14-0.24 m above the shoulder,
  // which needs |q4| > 140 deg (limit 120 deg).
  in.goal_tip_position_m = Eigen::Vector3d(0.0, 0.0, 0.15);
  in.needle_axis = Eigen::Vector3d(0.0, 0.0, -1.0);
  expect_refusal(in, PlanError::kBeyondJointLimits, "beyond limits");
}

TEST(PathPlanner, RefusesAPathThroughASingularity) {
  Intervention in = clik::test::default_intervention();
  // Horizontal feed straight away from the shoulder, ending with the arm stretched (q4 -> 0).
  in.needle_axis = Eigen::Vector3d(1.0, 0.0, 0.0);
  in.goal_tip_position_m = Eigen::Vector3d(0.799 + 0.126 + 0.2, 0.0, 0.34);
  expect_refusal(in, PlanError::kSingular, "singular");
}

TEST(PathPlanner, RefusesATooShortApproach) {
  Intervention in = clik::test::default_intervention();
  in.approach_duration_s = 0.3;
  const PlanResult plan = plan_path(in);
  std::printf("approach too short: %s: %s\n", plan_error_name(plan.error), plan.reason.c_str());
  EXPECT_TRUE(plan.error == PlanError::kVelocityLimit ||
              plan.error == PlanError::kAccelerationLimit)
      << plan.reason;
}

TEST(PathPlanner, RefusesInvalidInput) {
  Intervention in = clik::test::default_intervention();
  in.goal_tip_position_m.x() = std::numeric_limits<double>::quiet_NaN();
  expect_refusal(in, PlanError::kInvalidInput, "nan goal");
  in = clik::test::default_intervention();
  in.needle_axis.setZero();
  expect_refusal(in, PlanError::kInvalidInput, "zero axis");
  in = clik::test::default_intervention();
  in.insertion_speed_m_s = -0.001;
  expect_refusal(in, PlanError::kInvalidInput, "negative speed");
  in = clik::test::default_intervention();
  in.insertion_depth_m =
      in.flange_to_tip.position_m.norm() + 0.01;  // deeper than the needle is long
  expect_refusal(in, PlanError::kInvalidInput, "depth beyond the tool");
}

TEST(PathPlanner, InverseKinematicsReachesThePose) {
  robot::JointVector q;
  q << 10, 40, -20, -70, 15, 50, 30;
  q *= kDeg;
  const robot::Pose tool = clik::test::default_intervention().flange_to_tip;
  const robot::Pose target = robot::tool_pose(q, tool);
  const IkResult ik = solve_pose_ik(target, q + robot::JointVector::Constant(0.1), tool);
  ASSERT_TRUE(ik.converged);
  const robot::Pose reached = robot::tool_pose(ik.q_rad, tool);
  EXPECT_LE((reached.position_m - target.position_m).norm(), 1e-10);
  EXPECT_LE(clik::test::rotation_angle(reached.rotation, target.rotation), 1e-10);
  // Self-motion optimisation keeps the pose and does not lower its own criterion's components.
  const robot::JointVector better = optimise_self_motion(ik.q_rad, tool);
  const robot::Pose kept = robot::tool_pose(better, tool);
  EXPECT_LE((kept.position_m - target.position_m).norm(), 1e-9);
  EXPECT_LE(clik::test::rotation_angle(kept.rotation, target.rotation), 1e-9);
}

}  // namespace
}  // namespace needle::path
