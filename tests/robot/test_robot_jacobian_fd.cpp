// Both Jacobians against central differences of the forward kinematics at 100 random
// configurations (with and without a tool), and the tool pose against flange * tool.
#include <gtest/gtest.h>

#include <algorithm>

#include "firmware/robot/kinematics.hpp"
#include "tests/robot/robot_test_helpers.hpp"

namespace needle::robot {
namespace {

constexpr int kConfigurations = 100;
constexpr double kStep_rad = 1e-6;
constexpr double kFdTolerance = 1e-8;  // truncation ~h^2, rounding ~eps/h = 2e-10

Eigen::Vector3d vee(const Eigen::Matrix3d& w) {
  const Eigen::Matrix3d skew = 0.5 * (w - w.transpose());
  return Eigen::Vector3d(skew(2, 1), skew(0, 2), skew(1, 0));
}

// Central-difference geometric Jacobian: linear part from positions, angular from R' R^T.
Jacobian finite_difference_geometric(const JointVector& q, const Pose& tool) {
  const Pose at_q = tool_pose(q, tool);
  Jacobian j;
  for (int c = 0; c < kJoints; ++c) {
    JointVector qp = q, qm = q;
    qp(c) += kStep_rad;
    qm(c) -= kStep_rad;
    const Pose plus = tool_pose(qp, tool), minus = tool_pose(qm, tool);
    j.block<3, 1>(0, c) = (plus.position_m - minus.position_m) / (2 * kStep_rad);
    j.block<3, 1>(3, c) =
        vee((plus.rotation - minus.rotation) / (2 * kStep_rad) * at_q.rotation.transpose());
  }
  return j;
}

Jacobian finite_difference_analytic(const JointVector& q, const Pose& tool) {
  Jacobian j;
  for (int c = 0; c < kJoints; ++c) {
    JointVector qp = q, qm = q;
    qp(c) += kStep_rad;
    qm(c) -= kStep_rad;
    const Pose plus = tool_pose(qp, tool), minus = tool_pose(qm, tool);
    j.block<3, 1>(0, c) = (plus.position_m - minus.position_m) / (2 * kStep_rad);
    const Eigen::Vector3d ap = euler_zyx_abc_rad(plus.rotation),
                          am = euler_zyx_abc_rad(minus.rotation);
    for (int k = 0; k < 3; ++k)
      j(3 + k, c) = test::angle_difference(ap(k), am(k)) / (2 * kStep_rad);
  }
  return j;
}

class JacobianFiniteDifferences : public ::testing::TestWithParam<bool> {
 protected:
  Pose tool() const { return GetParam() ? test::test_needle_tool() : identity_pose(); }
};

TEST_P(JacobianFiniteDifferences, GeometricJacobianAgreesAt100RandomConfigurations) {
  test::RandomJointStates random(1234);
  for (int n = 0; n < kConfigurations; ++n) {
    const JointVector q = random.position();
    const double error =
        test::max_abs(geometric_jacobian(q, tool()) - finite_difference_geometric(q, tool()));
    EXPECT_LT(error, kFdTolerance) << "configuration " << n << " q = " << q.transpose();
  }
}

TEST_P(JacobianFiniteDifferences, AnalyticJacobianAgreesAt100RandomConfigurations) {
  test::RandomJointStates random(4321);
  for (int n = 0; n < kConfigurations; ++n) {
    const JointVector q = random.position();
    const Eigen::Vector3d abc = euler_zyx_abc_rad(tool_pose(q, tool()).rotation);
    // Near gimbal lock E^-1 grows like 1/cos B and so does the finite-difference error.
    const double cos_b = std::cos(abc(1));
    const Jacobian expected = finite_difference_analytic(q, tool());
    const double tolerance = kFdTolerance / std::min(1.0, cos_b * cos_b);
    const double error = test::max_abs(analytic_jacobian_zyx(q, tool()) - expected);
    EXPECT_LT(error, tolerance) << "configuration " << n << " q = " << q.transpose();
  }
}

TEST_P(JacobianFiniteDifferences, ToolKinematicsIsOnePassOfTheSameNumbers) {
  test::RandomJointStates random(99);
  for (int n = 0; n < 10; ++n) {
    const JointVector q = random.position();
    const ToolKinematics k = tool_kinematics(q, tool());
    const Pose expected = compose(flange_pose(q), tool());
    EXPECT_LT(test::max_abs(k.pose.position_m - expected.position_m), 1e-15);
    EXPECT_LT(test::max_abs(k.pose.rotation - expected.rotation), 1e-15);
    EXPECT_LT(test::max_abs(k.geometric_jacobian - geometric_jacobian(q, tool())), 1e-15);
  }
}

INSTANTIATE_TEST_SUITE_P(FlangeAndNeedleTool, JacobianFiniteDifferences,
                         ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& param_info) {
                           return param_info.param ? std::string("needle_tool")
                                                   : std::string("flange");
                         });

// The tool's linear velocity is the flange's plus omega x (tool offset in the base frame).
TEST(ToolJacobian, ShiftsTheFlangeJacobianByTheLeverArm) {
  test::RandomJointStates random(7);
  const Pose tool = test::test_needle_tool();
  for (int n = 0; n < 10; ++n) {
    const JointVector q = random.position();
    const Jacobian flange = geometric_jacobian(q, identity_pose());
    const Jacobian at_tool = geometric_jacobian(q, tool);
    const Eigen::Vector3d lever = flange_pose(q).rotation * tool.position_m;
    for (int c = 0; c < kJoints; ++c) {
      const Eigen::Vector3d omega = flange.block<3, 1>(3, c);
      const Eigen::Vector3d expected = flange.block<3, 1>(0, c) + omega.cross(lever);
      EXPECT_LT(test::max_abs(at_tool.block<3, 1>(0, c) - expected), 1e-14);
      EXPECT_EQ(test::max_abs(at_tool.block<3, 1>(3, c) - omega), 0.0);
    }
  }
}

}  // namespace
}  // namespace needle::robot
