#pragma once
// Rotation coordinates: KUKA A, B, C angles (ZYX Euler, R = Rz(A) Ry(B) Rx(C)) and the
// orientation error between two rotation matrices.
//
// Never subtract Euler angles to get an orientation error: a needle pointing down sits at the
// C = +-pi wrap, where C jumps by 2 pi for an arbitrarily small rotation. Use
// orientation_error_rad, which works on the rotation matrices.
#include <Eigen/Core>

namespace needle::robot {

// |cos B| below which the ZYX rate map is treated as singular (gimbal lock, B = +-pi/2).
inline constexpr double kZyxGimbalCosineMin = 1e-6;

// A, B, C of R = Rz(A) Ry(B) Rx(C); A, C in [-pi, pi], B in [-pi/2, pi/2]. Same convention as
// KDL's Rotation::GetEulerZYX: when |B| is within 1e-12 of pi/2, C is set to 0 and A takes the
// whole rotation about the vertical.
Eigen::Vector3d euler_zyx_abc_rad(const Eigen::Matrix3d& rotation);

// R = Rz(A) Ry(B) Rx(C).
Eigen::Matrix3d rotation_from_euler_zyx_abc(const Eigen::Vector3d& abc_rad);

// E(A, B) with omega = E * d(A, B, C)/dt (omega in the base frame).
Eigen::Matrix3d zyx_rates_to_angular_velocity(const Eigen::Vector3d& abc_rad);

// E^-1: d(A, B, C)/dt = E^-1 omega. At gimbal lock cos B is saturated at +-kZyxGimbalCosineMin
// so the result stays finite (and large); callers that must not move there check
// is_zyx_gimbal_locked first.
Eigen::Matrix3d angular_velocity_to_zyx_rates(const Eigen::Vector3d& abc_rad);

bool is_zyx_gimbal_locked(const Eigen::Vector3d& abc_rad);

// Axis-angle vector e (|e| in [0, pi]) of the rotation that takes `actual` to `desired`, in the
// base frame: desired = exp([e]x) * actual. Correct through the +-pi wrap of any Euler angle and
// near a half-turn (computed via a quaternion, not via acos of the trace).
Eigen::Vector3d orientation_error_rad(const Eigen::Matrix3d& desired,
                                      const Eigen::Matrix3d& actual);

}  // namespace needle::robot
