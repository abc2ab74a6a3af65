#include "firmware/gp/pose_coordinates.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace needle::gp {
namespace {
constexpr double kDegPerRad = 57.295779513082320877;
constexpr double kRadPerDeg = 1.0 / kDegPerRad;
}  // namespace

Eigen::Matrix3d rotation_from_abc_deg(const Eigen::Vector3d& abc_deg) {
  const Eigen::Vector3d abc = abc_deg * kRadPerDeg;
  return (Eigen::AngleAxisd(abc.x(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(abc.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(abc.z(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d abc_deg_from_rotation(const Eigen::Matrix3d& r) {
  const double cos_b = std::hypot(r(0, 0), r(1, 0));
  const double b = std::atan2(-r(2, 0), cos_b);
  double a = 0.0;
  double c = 0.0;
  if (cos_b > 1e-12) {
    a = std::atan2(r(1, 0), r(0, 0));
    c = std::atan2(r(2, 1), r(2, 2));
  } else {
    // Gimbal lock: only A - C (or A + C) is defined; put it all in A.
    a = std::atan2(-r(0, 1), r(1, 1));
  }
  return Eigen::Vector3d(a, b, c) * kDegPerRad;
}

Eigen::Vector3d rotation_vector_deg(const Eigen::Matrix3d& r) {
  // Through the quaternion: angle = 2 atan2(|v|, |w|) is well conditioned near the identity.
  const Eigen::AngleAxisd angle_axis(Eigen::Quaterniond(r).normalized());
  return angle_axis.axis() * (angle_axis.angle() * kDegPerRad);
}

Eigen::Matrix3d rotation_from_vector_deg(const Eigen::Vector3d& rotation_vector_deg) {
  const double angle_rad = rotation_vector_deg.norm() * kRadPerDeg;
  if (angle_rad < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle_rad, rotation_vector_deg.normalized()).toRotationMatrix();
}

Coordinates relative_coordinates(const TrackedPose& goal, const TrackedPose& pose) {
  Coordinates out;
  out.head<3>() = pose.position_mm - goal.position_mm;
  out.tail<3>() = rotation_vector_deg(rotation_from_abc_deg(pose.abc_deg) *
                                      rotation_from_abc_deg(goal.abc_deg).transpose());
  return out;
}

TrackedPose pose_from_coordinates(const TrackedPose& goal, const Coordinates& coordinates) {
  TrackedPose pose;
  pose.position_mm = goal.position_mm + coordinates.head<3>();
  pose.abc_deg = abc_deg_from_rotation(rotation_from_vector_deg(coordinates.tail<3>()) *
                                       rotation_from_abc_deg(goal.abc_deg));
  return pose;
}

}  // namespace needle::gp
