#pragma once
// Operations on rigid transforms (Pose) and their validation.
#include "firmware/robot/types.hpp"

namespace needle::robot {

Pose identity_pose();

// a * b: the pose b (given in frame a) expressed in a's parent frame.
Pose compose(const Pose& a, const Pose& b);

// The inverse transform.
Pose inverse(const Pose& pose);

// Pose with the given rotation and translation (convenience for tool frames).
Pose make_pose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& position_m);

// True when all entries are finite, rotation is orthonormal with det +1 (to tolerance) and
// the translation is finite. Use it before accepting a tool transform from outside.
bool is_valid_pose(const Pose& pose, double tolerance = 1e-9);

}  // namespace needle::robot
