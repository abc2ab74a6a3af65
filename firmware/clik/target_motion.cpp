#include "firmware/clik/target_motion.hpp"

#include <cmath>

namespace needle::clik {

namespace {
// Below this angle the closed forms lose digits to cancellation: use their Taylor series.
constexpr double kSmallAngle_rad = 1e-4;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),   //
      -v.y(), v.x(), 0.0;
  return s;
}
}  // namespace

Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  const double angle2 = angle * angle;
  double a, b;  // R = I + a [v]x + b [v]x^2
  if (angle < kSmallAngle_rad) {
    a = 1.0 - angle2 / 6.0;
    b = 0.5 - angle2 / 24.0;
  } else {
    a = std::sin(angle) / angle;
    b = (1.0 - std::cos(angle)) / angle2;
  }
  const Eigen::Matrix3d s = skew(v);
  return Eigen::Matrix3d::Identity() + a * s + b * s * s;
}

Eigen::Matrix3d so3_left_jacobian(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  const double angle2 = angle * angle;
  double a, b;  // J_l = I + a [v]x + b [v]x^2
  if (angle < kSmallAngle_rad) {
    a = 0.5 - angle2 / 24.0;
    b = 1.0 / 6.0 - angle2 / 120.0;
  } else {
    a = (1.0 - std::cos(angle)) / angle2;
    b = (angle - std::sin(angle)) / (angle2 * angle);
  }
  const Eigen::Matrix3d s = skew(v);
  return Eigen::Matrix3d::Identity() + a * s + b * s * s;
}

CartesianReference compose_reference(const PathSample& path, const Eigen::Vector3d& goal_position_m,
                                     const Eigen::Matrix<double, 6, 1>& motion_mean,
                                     const Eigen::Matrix<double, 6, 1>& motion_rate) {
  const Eigen::Vector3d dp = motion_mean.head<3>();
  const Eigen::Vector3d dtheta = motion_mean.tail<3>();
  const Eigen::Matrix3d r_target = rotation_from_vector(dtheta);
  const Eigen::Vector3d w_target = so3_left_jacobian(dtheta) * motion_rate.tail<3>();
  const Eigen::Vector3d lever_m = r_target * (path.tool_position_m - goal_position_m);

  CartesianReference reference;
  reference.rotation = r_target * path.tool_rotation;
  reference.position_m = goal_position_m + dp + lever_m;
  reference.velocity_m_s =
      motion_rate.head<3>() + w_target.cross(lever_m) + r_target * path.tool_velocity_m_s;
  reference.angular_velocity_rad_s = w_target + r_target * path.tool_angular_velocity_rad_s;
  return reference;
}

}  // namespace needle::clik
