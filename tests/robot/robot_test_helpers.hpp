#pragma once
// Shared helpers of the robot-model tests: oracle access, reproducible random joint states,
// finite-difference derivatives of the forward kinematics.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>

#include "firmware/robot/joint_limits.hpp"
#include "firmware/robot/kinematics.hpp"
#include "tests/support/test_data.hpp"

namespace needle::robot::test {

inline JointVector joint_vector(const nlohmann::json& array) {
  const Eigen::VectorXd v = needle::test::to_vector(array);
  EXPECT_EQ(v.size(), kJoints);
  JointVector q = JointVector::Zero();
  if (v.size() == kJoints) q = v;
  return q;
}

template <int Rows, int Cols>
Eigen::Matrix<double, Rows, Cols> fixed_matrix(const nlohmann::json& rows) {
  const Eigen::MatrixXd m = needle::test::to_matrix(rows);
  EXPECT_EQ(m.rows(), Rows);
  EXPECT_EQ(m.cols(), Cols);
  Eigen::Matrix<double, Rows, Cols> out = Eigen::Matrix<double, Rows, Cols>::Zero();
  if (m.rows() == Rows && m.cols() == Cols) out = m;
  return out;
}

inline double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

// Difference of two angles wrapped to (-pi, pi].
inline double angle_difference(double a, double b) { return std::remainder(a - b, 2.0 * kPi); }

// Uniform joint positions inside 95 % of the position limits, reproducible per seed.
class RandomJointStates {
 public:
  explicit RandomJointStates(unsigned seed) : engine_(seed) {}
  JointVector position() { return scaled(0.95 * lbr_med7_limits().position_rad); }
  JointVector velocity() { return scaled(lbr_med7_limits().velocity_rad_s); }
  JointVector acceleration() { return scaled(lbr_med7_limits().acceleration_rad_s2); }

 private:
  JointVector scaled(const JointVector& limit) {
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    JointVector v;
    for (int j = 0; j < kJoints; ++j) v(j) = unit(engine_) * limit(j);
    return v;
  }
  std::mt19937 engine_;
};

// A needle-like tool: 0.2 m out of the flange, tilted and offset (exercises every term).
inline Pose test_needle_tool() {
  const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  return make_pose(rotation, Eigen::Vector3d(0.01, -0.02, 0.2));
}

}  // namespace needle::robot::test
