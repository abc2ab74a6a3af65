// Damped least squares against Eigen's SVD pseudo-inverse, and its behaviour at singularities.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <random>

#include "firmware/clik/damped_least_squares.hpp"
#include "firmware/robot/joint_limits.hpp"
#include "firmware/robot/kinematics.hpp"

namespace needle::clik {
namespace {

constexpr double kDeg = robot::kPi / 180.0;
const robot::Pose kTool{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.2)};

robot::JointVector healthy_q() {
  robot::JointVector q;
  q << 4.1, 42.8, 0.4, -60.4, 0.3, 84.7, 4.4;
  return q * kDeg;
}

Eigen::Matrix<double, 7, 6> svd_pseudo_inverse(const robot::Jacobian& j) {
  const Eigen::JacobiSVD<robot::Jacobian> svd(j, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix<double, 7, 6> sigma_inv = Eigen::Matrix<double, 7, 6>::Zero();
  for (int i = 0; i < 6; ++i) sigma_inv(i, i) = 1.0 / svd.singularValues()(i);
  return svd.matrixV() * sigma_inv * svd.matrixU().transpose();
}

TEST(ClikDampedLeastSquares, UndampedEqualsPseudoInversePlusNullSpaceProjection) {
  std::mt19937 engine(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const robot::Jacobian j = robot::geometric_jacobian(healthy_q(), kTool);
  const Eigen::Matrix<double, 7, 6> pinv = svd_pseudo_inverse(j);
  for (SingularValue mode : {SingularValue::kExact, SingularValue::kWhenDamped}) {
    for (int n = 0; n < 20; ++n) {
      CartesianVector r;
      robot::JointVector z;
      for (int i = 0; i < 6; ++i) r(i) = unit(engine);
      for (int i = 0; i < 7; ++i) z(i) = unit(engine);
      const DampedSolution s = solve_damped_least_squares(j, r, z, 0.04, 0.04, mode);
      const robot::JointVector expected =
          pinv * r + (robot::JointMatrix::Identity() - pinv * j) * z;
      EXPECT_EQ(s.damping, 0.0);
      EXPECT_LE((s.qd_rad_s - expected).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LE((j * s.qd_rad_s - r).norm(), 1e-12);  // the null-space part does not move the tool
      EXPECT_LE(s.shortfall.norm(), 1e-12);
    }
  }
}

TEST(ClikDampedLeastSquares, ReportsTheSmallestSingularValue) {
  const robot::Jacobian j = robot::geometric_jacobian(healthy_q(), kTool);
  const Eigen::JacobiSVD<robot::Jacobian> svd(j);
  const DampedSolution exact = solve_damped_least_squares(j, CartesianVector::Zero(),
                                                          robot::JointVector::Zero(), 0.04, 0.04);
  EXPECT_TRUE(exact.singular_value_exact);
  EXPECT_NEAR(exact.min_singular_value, svd.singularValues()(5), 1e-12);
  const DampedSolution bound =
      solve_damped_least_squares(j, CartesianVector::Zero(), robot::JointVector::Zero(), 0.04, 0.04,
                                 SingularValue::kWhenDamped);
  EXPECT_FALSE(bound.singular_value_exact);
  EXPECT_EQ(bound.min_singular_value, 0.04);
  EXPECT_GT(svd.singularValues()(5), 0.04);
}

// DESIGN.md's singular poses that lose rank for this 7-axis arm: q = 0 (rank 3), q4 = 0 (rank 5),
// q2 = q6 = 0 together (rank 5). (q2 = 0 or q6 = 0 alone keeps rank 6: see the next test.)
TEST(ClikDampedLeastSquares, SingularPosesGiveBoundedVelocityAndReportTheLoss) {
  std::vector<robot::JointVector> poses;
  poses.push_back(robot::JointVector::Zero());
  robot::JointVector elbow = healthy_q();
  elbow(3) = 0.0;
  poses.push_back(elbow);
  robot::JointVector shoulder_and_wrist = healthy_q();
  shoulder_and_wrist(1) = shoulder_and_wrist(5) = 0.0;
  poses.push_back(shoulder_and_wrist);
  for (const robot::JointVector& q : poses) {
    const robot::Jacobian j = robot::geometric_jacobian(q, kTool);
    const Eigen::JacobiSVD<robot::Jacobian> svd(j, Eigen::ComputeFullU);
    // Ask for 10 mm/s and 0.1 rad/s along the lost direction (the last left singular vector).
    CartesianVector r = svd.matrixU().col(5);
    r.head<3>() *= 0.01;
    r.tail<3>() *= 0.1;
    const robot::JointVector z = robot::JointVector::Zero();
    for (SingularValue mode : {SingularValue::kExact, SingularValue::kWhenDamped}) {
      const DampedSolution s = solve_damped_least_squares(j, r, z, 0.04, 0.04, mode);
      ASSERT_TRUE(s.qd_rad_s.allFinite());
      EXPECT_TRUE(s.singular_value_exact);
      EXPECT_LE(s.min_singular_value, 1e-6) << q.transpose();
      EXPECT_NEAR(s.damping, 0.04, 1e-6);
      // |J^T (J J^T + l^2)^-1| <= 1 / (2 l)
      EXPECT_LE(s.qd_rad_s.norm(), r.norm() / (2.0 * 0.04) + 1e-12);
      EXPECT_LE((s.shortfall - (r - j * s.qd_rad_s)).norm(), 1e-12);
      EXPECT_GT(s.shortfall.norm(),
                0.5 * r.norm());  // the lost direction is reported as not delivered
    }
  }
}

// q2 = 0 or q6 = 0 alone aligns two axes, but the seventh joint keeps the rank at 6: no damping.
TEST(ClikDampedLeastSquares, AlignedAxesAloneNeedNoDamping) {
  for (int joint : {1, 5}) {
    robot::JointVector q = healthy_q();
    q(joint) = 0.0;
    const robot::Jacobian j = robot::geometric_jacobian(q, kTool);
    const CartesianVector r = CartesianVector::Constant(0.01);
    const DampedSolution s =
        solve_damped_least_squares(j, r, robot::JointVector::Zero(), 0.04, 0.04);
    EXPECT_GT(s.min_singular_value, 0.04);
    EXPECT_EQ(s.damping, 0.0);
    EXPECT_LE((j * s.qd_rad_s - r).norm(), 1e-12);
  }
}

TEST(ClikDampedLeastSquares, DampingGrowsSmoothlyBelowTheThreshold) {
  // Move q4 towards the stretched elbow: lambda rises continuously from 0 to max_damping.
  double previous = 0.0;
  for (double q4_deg : {-20.0, -10.0, -5.0, -2.0, -1.0, 0.0}) {
    robot::JointVector q = healthy_q();
    q(3) = q4_deg * kDeg;
    const robot::Jacobian j = robot::geometric_jacobian(q, kTool);
    const DampedSolution s = solve_damped_least_squares(j, CartesianVector::Zero(),
                                                        robot::JointVector::Zero(), 0.04, 0.04);
    EXPECT_GE(s.damping, previous);
    EXPECT_LE(s.damping, 0.04);
    previous = s.damping;
  }
  EXPECT_NEAR(previous, 0.04, 1e-6);
}

}  // namespace
}  // namespace needle::clik
