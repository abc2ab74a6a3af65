// CLIK at DESIGN.md's singular poses (q = 0, q2 = 0, q4 = 0, q6 = 0) under the breathing motion:
// finite, within the velocity limits, and the loss of accuracy is reported.
#include <gtest/gtest.h>

#include <cstdio>

#include "tests/clik/clik_test_helpers.hpp"

namespace needle::clik::test {
namespace {

struct SingularPose {
  robot::JointVector q;
  bool rank_deficient;  // q2 = 0 or q6 = 0 alone keeps rank 6 on this 7-axis arm
};

std::vector<SingularPose> singular_poses() {
  robot::JointVector healthy;
  healthy << 4.1, 42.8, 0.4, -60.4, 0.3, 84.7, 4.4;
  healthy *= kDeg;
  std::vector<SingularPose> poses{{robot::JointVector::Zero(), true}};
  for (int joint : {1, 3, 5}) {
    robot::JointVector q = healthy;
    q(joint) = 0.0;
    poses.push_back({q, joint == 3});
  }
  robot::JointVector q = healthy;
  q(1) = q(5) = 0.0;
  poses.push_back({q, true});
  return poses;
}

TEST(ClikSingular, NoNanBoundedVelocityAndReportedAccuracyLoss) {
  ClikParameters p;
  p.flange_to_tool = robot::Pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.2)};
  const robot::JointLimits& limits = robot::lbr_med7_limits();
  for (const SingularPose& pose : singular_poses()) {
    const robot::JointVector& q = pose.q;
    const robot::Pose at_q = robot::tool_pose(q, p.flange_to_tool);
    p.goal_position_m = at_q.position_m;
    const PathWindow window = held_window(q, p.flange_to_tool);
    HorizonGenerator generator(p);
    ASSERT_TRUE(generator.reset(q));
    PredictedTargetMotion motion;
    HorizonReference reference;
    HorizonDiagnostics d;
    bool any_damped = false;
    double worst_velocity_ratio = 0.0, smallest_sigma = 1e300, worst_shortfall = 0.0,
           worst_error = 0.0;
    for (int n = 0; n < 200; ++n) {
      SinusoidalMotion{}.fill(0.3 + n * kSamplePeriod_s,
                              motion);  // starts off the pose: a demanding transient
      const ClikStatus status = generator.generate(window, motion, reference, d);
      ASSERT_NE(status, ClikStatus::kInvalidInput);
      ASSERT_TRUE(reference.q_rad.allFinite() && reference.qd_rad_s.allFinite() &&
                  reference.qdd_rad_s2.allFinite());
      any_damped = any_damped || (status == ClikStatus::kAccuracyLoss && d.damped);
      for (int k = 0; k < kHorizonPoints; ++k)
        worst_velocity_ratio =
            std::max(worst_velocity_ratio, reference.qd_rad_s.row(k)
                                               .transpose()
                                               .cwiseQuotient(limits.velocity_rad_s)
                                               .cwiseAbs()
                                               .maxCoeff());
      smallest_sigma = std::min(smallest_sigma, d.smallest_singular_value);
      worst_shortfall = std::max(worst_shortfall, d.max_linear_velocity_shortfall_m_s);
      worst_error = std::max(worst_error, d.max_position_error_m);
    }
    std::printf(
        "singular q = [%s] deg: sigma_min %.2e, max |qd|/qd_max %.3f, velocity shortfall %.2e m/s, "
        "pose error %.2e m\n",
        [&] {
          static char text[128];
          std::snprintf(text, sizeof text, "%.0f %.0f %.0f %.0f %.0f %.0f %.0f", q(0) / kDeg,
                        q(1) / kDeg, q(2) / kDeg, q(3) / kDeg, q(4) / kDeg, q(5) / kDeg,
                        q(6) / kDeg);
          return text;
        }(),
        smallest_sigma, worst_velocity_ratio, worst_shortfall, worst_error);
    EXPECT_LE(worst_velocity_ratio, 1.0 + 1e-12);
    if (pose.rank_deficient) {
      EXPECT_TRUE(any_damped);
      EXPECT_LT(smallest_sigma, p.singular_value_threshold);
      EXPECT_GT(worst_shortfall, 0.0);  // the loss is reported, not hidden
    } else {
      EXPECT_GT(smallest_sigma, p.singular_value_threshold);  // the redundant joint keeps full rank
    }
  }
}

}  // namespace
}  // namespace needle::clik::test
