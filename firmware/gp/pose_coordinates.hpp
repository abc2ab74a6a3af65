#pragma once
// The six GP coordinates of a tracked pose relative to the goal pose p_goal:
//   x, y, z : position offset p - p_goal in the tracker (world) frame, mm;
//   rx,ry,rz: rotation vector (axis * angle) of R_rel = R * R_goal^T in the world frame, deg.
//
// Why a rotation vector of the *relative* rotation: breathing rotates the target by a few
// degrees about p_goal, so R_rel stays near the identity, where the log map is smooth and
// unique; it never comes near its own singularity at 180 deg. KUKA's A, B, C (ZYX Euler) of a
// needle pointing down sit at the +-180 deg wrap of C, so angles are only ever converted to and
// from rotation matrices, never subtracted.
#include <Eigen/Core>

#include "firmware/common/dimensions.hpp"

namespace needle::gp {

using Coordinates = Eigen::Matrix<double, kGpOutputs, 1>;

struct TrackedPose {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d abc_deg = Eigen::Vector3d::Zero();  // KUKA A, B, C: R = Rz(A) Ry(B) Rx(C)
};

// R = Rz(A) Ry(B) Rx(C).
Eigen::Matrix3d rotation_from_abc_deg(const Eigen::Vector3d& abc_deg);
// Inverse of rotation_from_abc_deg, B in [-90, 90], A and C in (-180, 180]; at B = +-90 deg, C = 0.
Eigen::Vector3d abc_deg_from_rotation(const Eigen::Matrix3d& r);

// Log map: rotation vector in deg, angle in [0, 180].
Eigen::Vector3d rotation_vector_deg(const Eigen::Matrix3d& r);
// Exp map.
Eigen::Matrix3d rotation_from_vector_deg(const Eigen::Vector3d& rotation_vector_deg);

// Coordinates of `pose` relative to `goal` (see above).
Coordinates relative_coordinates(const TrackedPose& goal, const TrackedPose& pose);
// Inverse: the pose whose coordinates relative to `goal` are `coordinates`.
TrackedPose pose_from_coordinates(const TrackedPose& goal, const Coordinates& coordinates);

}  // namespace needle::gp
