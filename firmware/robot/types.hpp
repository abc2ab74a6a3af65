#pragma once
// Fixed-size types of the robot model (KUKA LBR Med 7 R800, 7 revolute joints).
// Joint order A1..A7; SI units (rad, rad/s, rad/s^2, Nm, m, kg).
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products, rotations

#include "firmware/common/dimensions.hpp"

namespace needle::robot {

inline constexpr double kPi = 3.14159265358979323846;

using JointVector = Eigen::Matrix<double, kJoints, 1>;
using JointMatrix = Eigen::Matrix<double, kJoints, kJoints>;
// Rows: linear velocity (x, y, z) then angular velocity (x, y, z) or rotation-coordinate rates.
using Jacobian = Eigen::Matrix<double, kCartesianDof, kJoints>;

// A rigid transform. As a tool transform it maps flange coordinates to tool coordinates:
// p_flange = rotation * p_tool + position_m; as a robot pose it is expressed in the base frame.
struct Pose {
  Eigen::Matrix3d rotation;
  Eigen::Vector3d position_m;
};

}  // namespace needle::robot
