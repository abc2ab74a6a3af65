#include "firmware/robot/joint_limits.hpp"

#include <cmath>

namespace needle::robot {

namespace {
JointVector to_joint_vector(const std::array<double, kJoints>& values) {
  JointVector v;
  for (int j = 0; j < kJoints; ++j) v(j) = values[static_cast<std::size_t>(j)];
  return v;
}

JointLimits make_lbr_med7_limits() {
  return JointLimits{to_joint_vector(lbr_med7::kPositionLimit_rad),
                     to_joint_vector(lbr_med7::kVelocityLimit_rad_s),
                     to_joint_vector(lbr_med7::kAccelerationLimit_rad_s2),
                     to_joint_vector(lbr_med7::kTorqueLimit_Nm)};
}
}  // namespace

const JointLimits& lbr_med7_limits() {
  static const JointLimits limits = make_lbr_med7_limits();
  return limits;
}

JointCheckResult check_symmetric_limit(const JointVector& value, const JointVector& limit,
                                       double slack) {
  for (int j = 0; j < kJoints; ++j)
    if (!std::isfinite(value(j))) return JointCheckResult{JointCheck::kNotFinite, j};
  for (int j = 0; j < kJoints; ++j)
    if (!(std::abs(value(j)) <= limit(j) + slack))
      return JointCheckResult{JointCheck::kOutOfRange, j};
  return JointCheckResult{JointCheck::kOk, -1};
}

JointCheckResult check_position(const JointLimits& limits, const JointVector& q_rad) {
  return check_symmetric_limit(q_rad, limits.position_rad, kStateCheckSlack);
}
JointCheckResult check_velocity(const JointLimits& limits, const JointVector& qd_rad_s) {
  return check_symmetric_limit(qd_rad_s, limits.velocity_rad_s, kStateCheckSlack);
}
JointCheckResult check_acceleration(const JointLimits& limits, const JointVector& qdd_rad_s2) {
  return check_symmetric_limit(qdd_rad_s2, limits.acceleration_rad_s2);
}
JointCheckResult check_torque(const JointLimits& limits, const JointVector& tau_Nm) {
  return check_symmetric_limit(tau_Nm, limits.torque_Nm);
}

JointVector clamp_symmetric(const JointVector& value, const JointVector& limit) {
  JointVector out;
  for (int j = 0; j < kJoints; ++j) {
    const double v = std::isfinite(value(j)) ? value(j) : 0.0;
    out(j) = v > limit(j) ? limit(j) : (v < -limit(j) ? -limit(j) : v);
  }
  return out;
}

}  // namespace needle::robot
