// KUKA A, B, C (ZYX Euler) angles and the rotation-matrix orientation error, with the needle
// pointing down (C at the +-pi wrap) and near half-turns.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "firmware/robot/rotation.hpp"
#include "tests/robot/robot_test_helpers.hpp"

namespace needle::robot {
namespace {

Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

TEST(EulerZyx, RoundTripsOverTheWholeRange) {
  std::mt19937 engine(5);
  std::uniform_real_distribution<double> ac(-kPi, kPi), b(-kPi / 2 + 1e-3, kPi / 2 - 1e-3);
  for (int n = 0; n < 1000; ++n) {
    const Eigen::Vector3d abc(ac(engine), b(engine), ac(engine));
    const Eigen::Matrix3d r = rotation_from_euler_zyx_abc(abc);
    // Independent construction: Rz(A) Ry(B) Rx(C) from three axis-angle matrices.
    const Eigen::Matrix3d expected = rot(Eigen::Vector3d::UnitZ(), abc(0)) *
                                     rot(Eigen::Vector3d::UnitY(), abc(1)) *
                                     rot(Eigen::Vector3d::UnitX(), abc(2));
    EXPECT_LT(test::max_abs(r - expected), 1e-15);
    const Eigen::Vector3d back = euler_zyx_abc_rad(r);
    for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(test::angle_difference(back(k), abc(k))), 1e-12);
  }
}

TEST(EulerZyx, NeedlePointingDownSitsAtTheCWrap) {
  // Tool z-axis pointing down (rotation pi about x): C = +-pi. Tiny tilts either way flip its sign.
  const Eigen::Vector3d plus = euler_zyx_abc_rad(rot(Eigen::Vector3d::UnitX(), kPi - 1e-6));
  const Eigen::Vector3d minus = euler_zyx_abc_rad(rot(Eigen::Vector3d::UnitX(), kPi + 1e-6));
  EXPECT_NEAR(plus(2), kPi - 1e-6, 1e-12);
  EXPECT_NEAR(minus(2), -kPi + 1e-6, 1e-12);
  // Subtracting Euler angles would report almost 2 pi; the matrix error is 2e-6 rad.
  const Eigen::Vector3d e =
      orientation_error_rad(rotation_from_euler_zyx_abc(plus), rotation_from_euler_zyx_abc(minus));
  EXPECT_NEAR(e.norm(), 2e-6, 1e-12);
  EXPECT_NEAR(e.x(), -2e-6, 1e-12);  // plus = Rx(-2e-6) * minus
}

TEST(EulerZyx, GimbalLockFollowsTheKdlConvention) {
  const Eigen::Matrix3d r = rotation_from_euler_zyx_abc(Eigen::Vector3d(0.7, kPi / 2, 0.0));
  const Eigen::Vector3d abc = euler_zyx_abc_rad(r);
  EXPECT_NEAR(abc(1), kPi / 2, 1e-9);
  EXPECT_EQ(abc(2), 0.0);
  EXPECT_LT(test::max_abs(rotation_from_euler_zyx_abc(abc) - r), 1e-12);
  EXPECT_TRUE(is_zyx_gimbal_locked(abc));
  EXPECT_TRUE(angular_velocity_to_zyx_rates(abc).allFinite());
}

TEST(EulerZyx, RateMapsAreInverseAwayFromGimbalLock) {
  const Eigen::Vector3d abc(2.9, -0.8, -3.1);
  EXPECT_LT(test::max_abs(angular_velocity_to_zyx_rates(abc) * zyx_rates_to_angular_velocity(abc) -
                          Eigen::Matrix3d::Identity()),
            1e-14);
  // E maps ABC rates to omega: compare with the finite-difference angular velocity.
  const Eigen::Vector3d rates(0.3, -0.2, 0.5);
  constexpr double h = 1e-6;
  const Eigen::Matrix3d rp = rotation_from_euler_zyx_abc(abc + h * rates),
                        rm = rotation_from_euler_zyx_abc(abc - h * rates);
  const Eigen::Matrix3d w = (rp - rm) / (2 * h) * rotation_from_euler_zyx_abc(abc).transpose();
  const Eigen::Vector3d omega(0.5 * (w(2, 1) - w(1, 2)), 0.5 * (w(0, 2) - w(2, 0)),
                              0.5 * (w(1, 0) - w(0, 1)));
  EXPECT_LT(test::max_abs(zyx_rates_to_angular_velocity(abc) * rates - omega), 1e-9);
}

TEST(OrientationError, IsTheAxisAngleThatTakesActualToDesired) {
  std::mt19937 engine(6);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), angle(0.0, kPi - 1e-9);
  for (int n = 0; n < 1000; ++n) {
    const Eigen::Vector3d axis =
        Eigen::Vector3d(unit(engine), unit(engine), unit(engine)).normalized();
    const double theta = angle(engine);
    const Eigen::Matrix3d actual = rotation_from_euler_zyx_abc(
        Eigen::Vector3d(3 * unit(engine), 1.5 * unit(engine), 3 * unit(engine)));
    const Eigen::Matrix3d desired = rot(axis, theta) * actual;
    const Eigen::Vector3d e = orientation_error_rad(desired, actual);
    EXPECT_LT((e - theta * axis).norm(), 1e-9) << "theta " << theta;
    // exp(e) actual == desired (Eigen's exponential is independent of the quaternion log).
    EXPECT_LT(test::max_abs(rot(e, e.norm()) * actual - desired), 1e-12);
  }
}

TEST(OrientationError, NearAndAtHalfTurn) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
  const Eigen::Matrix3d actual = rotation_from_euler_zyx_abc(Eigen::Vector3d(0.3, 0.2, kPi));
  for (double theta : {kPi - 1e-4, kPi - 1e-8, kPi}) {
    const Eigen::Matrix3d desired = rot(axis, theta) * actual;
    const Eigen::Vector3d e = orientation_error_rad(desired, actual);
    EXPECT_NEAR(e.norm(), theta, 1e-9);
    // Axis known up to sign at exactly pi (both are the same rotation).
    EXPECT_NEAR(std::abs(e.normalized().dot(axis)), 1.0, 1e-9);
    EXPECT_LT(test::max_abs(rot(e, e.norm()) * actual - desired), 1e-9);
  }
}

TEST(OrientationError, ZeroForEqualRotationsAndAntisymmetric) {
  const Eigen::Matrix3d a = rotation_from_euler_zyx_abc(Eigen::Vector3d(-3.1, 0.4, 3.13));
  const Eigen::Matrix3d b = rotation_from_euler_zyx_abc(Eigen::Vector3d(3.1, 0.41, -3.12));
  EXPECT_LT(orientation_error_rad(a, a).norm(), 1e-15);
  // e(b, a) is in the base frame, e(a, b) = -e(b, a) for the same pair.
  EXPECT_LT((orientation_error_rad(a, b) + orientation_error_rad(b, a)).norm(), 1e-14);
  // A and C differ by ~2 pi numerically, the rotations by a few hundredths of a radian.
  EXPECT_LT(orientation_error_rad(a, b).norm(), 0.15);
}

TEST(PoseValidation, AcceptsRotationsAndRejectsGarbage) {
  EXPECT_TRUE(is_valid_pose(test::test_needle_tool()));
  Pose bad = test::test_needle_tool();
  bad.rotation(0, 0) += 1e-3;
  EXPECT_FALSE(is_valid_pose(bad));
  bad = test::test_needle_tool();
  bad.rotation.col(0) *= -1.0;  // reflection, det = -1
  EXPECT_FALSE(is_valid_pose(bad));
  bad = test::test_needle_tool();
  bad.position_m.y() = std::nan("");
  EXPECT_FALSE(is_valid_pose(bad));
  const Pose tool = test::test_needle_tool();
  const Pose round_trip = compose(tool, inverse(tool));
  EXPECT_LT(test::max_abs(round_trip.rotation - Eigen::Matrix3d::Identity()), 1e-15);
  EXPECT_LT(test::max_abs(round_trip.position_m), 1e-16);
}

}  // namespace
}  // namespace needle::robot
