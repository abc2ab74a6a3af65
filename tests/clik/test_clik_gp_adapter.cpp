// The GP-to-CLIK conversion against the GP module's own pose coordinates: the target pose the
// GP coordinates describe (gp::pose_from_coordinates, tracker frame), registered into the base
// frame, must equal the CLIK's composition of the converted motion.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "firmware/clik/gp_motion_adapter.hpp"
#include "firmware/clik/target_motion.hpp"
#include "firmware/gp/pose_coordinates.hpp"

namespace needle::clik {
namespace {

TEST(ClikGpAdapter, ConvertedMotionReproducesTheTrackedPoseInTheBaseFrame) {
  const Eigen::Matrix3d r_bt =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.5, 1.0).normalized()).toRotationMatrix();
  const Eigen::Vector3d t_bt_m(1.2, -0.4, 0.3);
  gp::TrackedPose goal;
  goal.position_mm = Eigen::Vector3d(-300.0, 250.0, 1400.0);
  goal.abc_deg = Eigen::Vector3d(20.0, -10.0, 179.0);  // needle-like, near the C wrap

  gp::HorizonPrediction prediction;
  prediction.step_s = kSamplePeriod_s;
  for (int k = 0; k < kHorizonPoints; ++k) {
    prediction.mean.col(k) << 3.0 + k, -2.0, 7.5, 0.3, -0.2 + 0.01 * k, 0.25;
    prediction.mean_rate.col(k) << 10.0, 0.0, -5.0, 0.5, 0.1, -0.2;
  }
  PredictedTargetMotion motion;
  ASSERT_TRUE(motion_from_gp_prediction(prediction, r_bt, motion));

  const Eigen::Matrix3d goal_rotation_b = r_bt * gp::rotation_from_abc_deg(goal.abc_deg);
  const Eigen::Vector3d goal_b_m = r_bt * goal.position_mm * 1e-3 + t_bt_m;
  for (int k : {0, 13, 30}) {
    const gp::TrackedPose moved = gp::pose_from_coordinates(goal, prediction.mean.col(k));
    const Eigen::Vector3d expected_position_m = r_bt * moved.position_mm * 1e-3 + t_bt_m;
    const Eigen::Matrix3d expected_rotation = r_bt * gp::rotation_from_abc_deg(moved.abc_deg);
    // The needle tip sitting exactly at p_goal with the goal's orientation, displaced by the
    // motion.
    PathSample at_goal{};
    at_goal.tool_position_m = goal_b_m;
    at_goal.tool_rotation = goal_rotation_b;
    at_goal.tool_velocity_m_s.setZero();
    at_goal.tool_angular_velocity_rad_s.setZero();
    const CartesianReference r = compose_reference(
        at_goal, goal_b_m, motion.mean.row(k).transpose(), motion.rate.row(k).transpose());
    EXPECT_LE((r.position_m - expected_position_m).norm(), 1e-12);
    EXPECT_LE((r.rotation - expected_rotation).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_NEAR(motion.rate.row(0).head<3>().norm(), std::sqrt(125.0) * 1e-3,
              1e-15);  // mm/s -> m/s, rotated
}

TEST(ClikGpAdapter, RejectsBadInput) {
  gp::HorizonPrediction prediction;
  prediction.step_s = kSamplePeriod_s;
  prediction.mean.setZero();
  prediction.mean_rate.setZero();
  PredictedTargetMotion motion;
  EXPECT_TRUE(motion_from_gp_prediction(prediction, Eigen::Matrix3d::Identity(), motion));
  EXPECT_FALSE(motion_from_gp_prediction(prediction, 2.0 * Eigen::Matrix3d::Identity(), motion));
  prediction.step_s = 0.01;
  EXPECT_FALSE(motion_from_gp_prediction(prediction, Eigen::Matrix3d::Identity(), motion));
  prediction.step_s = kSamplePeriod_s;
  prediction.mean_rate(2, 7) = std::nan("");
  EXPECT_FALSE(motion_from_gp_prediction(prediction, Eigen::Matrix3d::Identity(), motion));
}

}  // namespace
}  // namespace needle::clik
