#include "firmware/robot/pose.hpp"

#include <Eigen/LU>  // determinant
#include <cmath>

namespace needle::robot {

Pose identity_pose() { return Pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()}; }

Pose compose(const Pose& a, const Pose& b) {
  return Pose{a.rotation * b.rotation, a.rotation * b.position_m + a.position_m};
}

Pose inverse(const Pose& pose) {
  const Eigen::Matrix3d rotation_t = pose.rotation.transpose();
  return Pose{rotation_t, -(rotation_t * pose.position_m)};
}

Pose make_pose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& position_m) {
  return Pose{rotation, position_m};
}

bool is_valid_pose(const Pose& pose, double tolerance) {
  if (!pose.rotation.allFinite() || !pose.position_m.allFinite()) return false;
  const double orthonormality_error =
      (pose.rotation.transpose() * pose.rotation - Eigen::Matrix3d::Identity())
          .cwiseAbs()
          .maxCoeff();
  if (!(orthonormality_error <= tolerance)) return false;
  return std::abs(pose.rotation.determinant() - 1.0) <= tolerance;
}

}  // namespace needle::robot
