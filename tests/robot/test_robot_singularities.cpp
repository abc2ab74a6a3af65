// Singular configurations of DESIGN.md (q = 0, q2 = 0, q4 = 0, q6 = 0): rank of the Jacobian and
// no NaN/inf anywhere in the model there; the analytic Jacobian at ZYX gimbal lock stays finite.
#include <gtest/gtest.h>

#include <Eigen/SVD>

#include "firmware/robot/dynamics.hpp"
#include "firmware/robot/kinematics.hpp"
#include "tests/robot/robot_test_helpers.hpp"

namespace needle::robot {
namespace {

int rank_of(const Jacobian& j) {
  const Eigen::JacobiSVD<Jacobian> svd(j);
  const auto& s = svd.singularValues();
  int rank = 0;
  for (int k = 0; k < s.size(); ++k)
    if (s(k) > 1e-9 * s(0)) ++rank;
  return rank;
}

// Generic joint values (none of them singular) to fill the joints not set to zero.
JointVector generic_q() {
  JointVector q;
  q << 0.4, -0.7, 0.9, 1.1, -0.6, 0.8, 0.3;
  return q;
}

void expect_model_finite(const JointVector& q) {
  const Pose tool = test::test_needle_tool();
  EXPECT_TRUE(flange_pose(q).rotation.allFinite() && flange_pose(q).position_m.allFinite());
  EXPECT_TRUE(geometric_jacobian(q, tool).allFinite());
  EXPECT_TRUE(analytic_jacobian_zyx(q, tool).allFinite());
  EXPECT_TRUE(analytic_jacobian_zyx(q, identity_pose()).allFinite());
  const JointVector qd = JointVector::Constant(0.3), qdd = JointVector::Constant(-0.5);
  for (const DynamicsParameters* p : {&med7_cad_parameters(), &iiwa7_parameters()}) {
    EXPECT_TRUE(inverse_dynamics(*p, q, qd, qdd).allFinite());
    EXPECT_TRUE(mass_matrix(*p, q).allFinite());
    EXPECT_TRUE(forward_dynamics(*p, q, qd, JointVector::Constant(1.0)).allFinite());
  }
}

TEST(Singularities, ZeroConfigurationHasRankThree) {
  // All of A1, A3, A5, A7 on the vertical line; A2, A4, A6 parallel: x-translation and y-rotation
  // (2) plus the common z-rotation (1).
  const JointVector q = JointVector::Zero();
  EXPECT_EQ(rank_of(geometric_jacobian(q, identity_pose())), 3);
  expect_model_finite(q);
}

TEST(Singularities, ShoulderSingularityQ2ZeroAlignsA1AndA3) {
  JointVector q = generic_q();
  q(1) = 0.0;
  const Jacobian j = geometric_jacobian(q, test::test_needle_tool());
  // A1 and A3 share one axis line: identical columns. The seventh joint absorbs it: rank stays 6.
  EXPECT_LT(test::max_abs(j.col(0) - j.col(2)), 1e-15);
  EXPECT_EQ(rank_of(j), 6);
  expect_model_finite(q);
}

TEST(Singularities, ElbowStretchedQ4ZeroLosesTheRadialDirection) {
  JointVector q = generic_q();
  q(3) = 0.0;
  const Jacobian flange_j = geometric_jacobian(q, identity_pose());
  // Shoulder-wrist distance is at its maximum: no joint velocity moves the wrist centre along
  // the shoulder-wrist line, so the Jacobian loses one rank.
  EXPECT_EQ(rank_of(flange_j), 5);
  expect_model_finite(q);
}

TEST(Singularities, WristSingularityQ6ZeroAlignsA5AndA7) {
  JointVector q = generic_q();
  q(5) = 0.0;
  const Jacobian j = geometric_jacobian(q, identity_pose());
  EXPECT_LT(test::max_abs(j.col(4) - j.col(6)), 1e-15);
  EXPECT_EQ(rank_of(j), 6);
  expect_model_finite(q);
}

TEST(Singularities, ShoulderAndWristTogetherLoseOneRank) {
  JointVector q = generic_q();
  q(1) = 0.0;
  q(5) = 0.0;
  EXPECT_EQ(rank_of(geometric_jacobian(q, identity_pose())), 5);
  expect_model_finite(q);
}

TEST(Singularities, StretchedVerticalArmWithTwistedAxesHasRankFour) {
  // q2 = q4 = q6 = 0 puts A1, A3, A5, A7 on one vertical line (one column, z-rotation). Unlike
  // q = 0, the horizontal axes A2, A4, A6 point in different directions when q1, q3, q5 != 0, so
  // they add three independent columns: rank 4, not 3.
  JointVector q = generic_q();
  q(1) = q(3) = q(5) = 0.0;
  const Jacobian j = geometric_jacobian(q, identity_pose());
  EXPECT_LT(test::max_abs(j.col(0) - j.col(2)) + test::max_abs(j.col(0) - j.col(4)) +
                test::max_abs(j.col(0) - j.col(6)),
            1e-15);
  EXPECT_EQ(rank_of(j), 4);
  expect_model_finite(q);
}

TEST(Singularities, AnalyticJacobianAtGimbalLockIsFinite) {
  // Tool x-axis along base -z at q = 0: B = +pi/2 exactly.
  const Pose tool = make_pose(rotation_from_euler_zyx_abc(Eigen::Vector3d(0.0, kPi / 2, 0.0)),
                              Eigen::Vector3d::Zero());
  const Pose pose = tool_pose(JointVector::Zero(), tool);
  const Eigen::Vector3d abc = euler_zyx_abc_rad(pose.rotation);
  EXPECT_TRUE(is_zyx_gimbal_locked(abc));
  const Jacobian j = analytic_jacobian_zyx(JointVector::Zero(), tool);
  EXPECT_TRUE(j.allFinite());
  // The position rows are unaffected.
  EXPECT_EQ(
      test::max_abs(j.topRows<3>() - geometric_jacobian(JointVector::Zero(), tool).topRows<3>()),
      0.0);
}

TEST(Singularities, NonFiniteJointInputIsRejectedByThePositionCheck) {
  JointVector q = generic_q();
  q(2) = std::nan("");
  EXPECT_FALSE(check_position(lbr_med7_limits(), q).ok());
}

}  // namespace
}  // namespace needle::robot
