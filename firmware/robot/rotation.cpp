#include "firmware/robot/rotation.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace needle::robot {

namespace {
constexpr double kHalfPi = 1.57079632679489661923;
constexpr double kGimbalPitchMargin_rad = 1e-12;  // as KDL's GetRPY

// cos B kept away from zero with its sign (B in [-pi/2, pi/2] gives cos B >= 0).
double saturated_cos_pitch(double pitch_rad) {
  const double c = std::cos(pitch_rad);
  return c < kZyxGimbalCosineMin ? kZyxGimbalCosineMin : c;
}
}  // namespace

Eigen::Vector3d euler_zyx_abc_rad(const Eigen::Matrix3d& r) {
  const double b = std::atan2(-r(2, 0), std::sqrt(r(0, 0) * r(0, 0) + r(1, 0) * r(1, 0)));
  if (std::abs(b) > kHalfPi - kGimbalPitchMargin_rad) {
    return Eigen::Vector3d(std::atan2(-r(0, 1), r(1, 1)), b, 0.0);
  }
  return Eigen::Vector3d(std::atan2(r(1, 0), r(0, 0)), b, std::atan2(r(2, 1), r(2, 2)));
}

Eigen::Matrix3d rotation_from_euler_zyx_abc(const Eigen::Vector3d& abc_rad) {
  return (Eigen::AngleAxisd(abc_rad(0), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(abc_rad(1), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(abc_rad(2), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Matrix3d zyx_rates_to_angular_velocity(const Eigen::Vector3d& abc_rad) {
  // omega = A' z + B' Rz(A) y + C' Rz(A) Ry(B) x
  const double sa = std::sin(abc_rad(0)), ca = std::cos(abc_rad(0));
  const double sb = std::sin(abc_rad(1)), cb = std::cos(abc_rad(1));
  Eigen::Matrix3d e;
  e << 0.0, -sa, ca * cb,  //
      0.0, ca, sa * cb,    //
      1.0, 0.0, -sb;
  return e;
}

Eigen::Matrix3d angular_velocity_to_zyx_rates(const Eigen::Vector3d& abc_rad) {
  const double sa = std::sin(abc_rad(0)), ca = std::cos(abc_rad(0));
  const double sb = std::sin(abc_rad(1));
  const double cb = saturated_cos_pitch(abc_rad(1));
  Eigen::Matrix3d e_inv;
  e_inv << ca * sb / cb, sa * sb / cb, 1.0,  //
      -sa, ca, 0.0,                          //
      ca / cb, sa / cb, 0.0;
  return e_inv;
}

bool is_zyx_gimbal_locked(const Eigen::Vector3d& abc_rad) {
  return !(std::abs(std::cos(abc_rad(1))) >= kZyxGimbalCosineMin);
}

Eigen::Vector3d orientation_error_rad(const Eigen::Matrix3d& desired,
                                      const Eigen::Matrix3d& actual) {
  const Eigen::Matrix3d error_rotation = desired * actual.transpose();
  const Eigen::AngleAxisd error{Eigen::Quaterniond(error_rotation)};
  return error.angle() * error.axis();
}

}  // namespace needle::robot
