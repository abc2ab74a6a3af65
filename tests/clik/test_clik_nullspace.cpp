// The null-space term: it moves the joints but not the tool, and the posture feedback keeps the
// elbow on the planned one.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cstdio>

#include "tests/clik/clik_run.hpp"

namespace needle::clik::test {
namespace {

TEST(ClikNullSpace, NullSpaceVelocityChangesJointsButNotTheToolPose) {
  const path::PlannedPath& path = default_path();
  const ClikParameters p = parameters_for(path);
  const std::size_t i0 = first_sample_of(path, path::Phase::kInsertion) + 1000;
  PathWindow window, pushed;
  ASSERT_TRUE(fill_path_window(path.samples.data(), path.samples.size(), i0, window));
  pushed = window;
  for (PathSample& s : pushed)
    s.qd_rad_s += robot::JointVector::Constant(0.2);  // a strong elbow push
  PredictedTargetMotion motion;
  SinusoidalMotion{}.fill(0.0, motion);
  // Start on the composed reference so there is no transient.
  HorizonReference plain, with_push;
  HorizonDiagnostics d;
  ASSERT_EQ(generate_horizon(p, window[0].q_rad, window, motion, plain, d), ClikStatus::kOk);
  const robot::JointVector q0 = plain.q_rad.row(10).transpose();  // a point on the tracked motion
  PathWindow shifted_plain, shifted_push;
  ASSERT_TRUE(fill_path_window(path.samples.data(), path.samples.size(), i0 + 10, shifted_plain));
  shifted_push = shifted_plain;
  for (PathSample& s : shifted_push) s.qd_rad_s += robot::JointVector::Constant(0.2);
  SinusoidalMotion{}.fill(10 * kSamplePeriod_s, motion);
  ASSERT_EQ(generate_horizon(p, q0, shifted_plain, motion, plain, d), ClikStatus::kOk);
  ASSERT_EQ(generate_horizon(p, q0, shifted_push, motion, with_push, d), ClikStatus::kOk);

  double max_joint_difference = 0.0, max_position_difference = 0.0, max_angle_difference = 0.0;
  for (int k = 0; k < kHorizonPoints; ++k) {
    const robot::Pose a = robot::tool_pose(plain.q_rad.row(k).transpose(), p.flange_to_tool);
    const robot::Pose b = robot::tool_pose(with_push.q_rad.row(k).transpose(), p.flange_to_tool);
    max_joint_difference = std::max(
        max_joint_difference, (plain.q_rad.row(k) - with_push.q_rad.row(k)).cwiseAbs().maxCoeff());
    max_position_difference =
        std::max(max_position_difference, (a.position_m - b.position_m).norm());
    max_angle_difference = std::max(max_angle_difference, rotation_angle(a.rotation, b.rotation));
  }
  std::printf("null-space push: joints differ by %.3e rad, tool by %.3e m / %.3e deg\n",
              max_joint_difference, max_position_difference, max_angle_difference / kDeg);
  // The push moved the joints by > 1e-3 rad (~1 mm at the tip if it were not in the null space)
  // while the tip moved by less than both runs' own tracking error.
  EXPECT_GE(max_joint_difference, 1e-3);
  EXPECT_LE(max_position_difference, 1e-8);
  EXPECT_LE(max_angle_difference, 2e-6 * kDeg);
}

// Component of q_r - q_path inside the null space of J(q_path): the elbow's deviation.
double elbow_deviation(const robot::JointVector& q, const robot::JointVector& q_path,
                       const robot::Pose& tool) {
  const robot::Jacobian j = robot::geometric_jacobian(q_path, tool);
  const Eigen::JacobiSVD<robot::Jacobian> svd(j, Eigen::ComputeFullV);
  const robot::JointVector null_direction = svd.matrixV().col(6);
  return std::abs(null_direction.dot(q - q_path));
}

TEST(ClikNullSpace, PostureFeedbackKeepsTheElbowNearThePlannedOne) {
  const path::PlannedPath& path = default_path();
  const std::size_t first = first_sample_of(path, path::Phase::kInsertion);
#ifdef NDEBUG
  const std::size_t cycles = 3000;
#else
  const std::size_t cycles = 600;
#endif
  double deviation[2] = {0.0, 0.0};
  const double gains[2] = {2.0, 0.0};
  for (int g = 0; g < 2; ++g) {
    ClikParameters p = parameters_for(path);
    p.nullspace_posture_gain_1_s = gains[g];
    const RunSummary s = run_cycles(path, first, cycles, SinusoidalMotion{}, p, 60);
    for (std::size_t n = 0; n < s.first_points.size(); ++n)
      deviation[g] = std::max(
          deviation[g],
          elbow_deviation(s.first_points[n], path.samples[first + n].q_rad, p.flange_to_tool));
    EXPECT_LE(s.max_position_error_m, 1e-6);
    EXPECT_LT(s.max_position_ratio, 1.0);
  }
  std::printf(
      "elbow (null-space) deviation from the plan: %.3e rad with Kn = 2, %.3e rad with Kn = 0\n",
      deviation[0], deviation[1]);
  EXPECT_LE(deviation[0], 1.0 * kDeg);
  EXPECT_LE(deviation[0], deviation[1] + 1e-9);  // the feedback never makes it worse
}

}  // namespace
}  // namespace needle::clik::test
