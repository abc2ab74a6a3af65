#pragma once
// Joint limits of the LBR Med 7 R800 (symmetric, +-value) and checks of joint data against them.
// Source: shared/DESIGN.md section 3 (position, velocity and torque from the KUKA data sheets;
// accelerations are estimates). The one definition of these limits: the CANopen master, the
// simulated drives and plant take them from here, and the MPC generator refuses a
// codegen/mpc/mpc_problem.json whose limits differ.
#include <array>
#include <cstdint>

#include "firmware/robot/types.hpp"

namespace needle::robot {

namespace lbr_med7 {
inline constexpr double kDeg = kPi / 180.0;
inline constexpr std::array<double, kJoints> kPositionLimit_rad = {
    170 * kDeg, 120 * kDeg, 170 * kDeg, 120 * kDeg, 170 * kDeg, 120 * kDeg, 175 * kDeg};
inline constexpr std::array<double, kJoints> kVelocityLimit_rad_s = {
    98 * kDeg, 98 * kDeg, 100 * kDeg, 130 * kDeg, 140 * kDeg, 180 * kDeg, 180 * kDeg};
inline constexpr std::array<double, kJoints> kAccelerationLimit_rad_s2 = {8.65,  5.44,  5.69, 11.01,
                                                                          11.78, 13.76, 13.17};
inline constexpr std::array<double, kJoints> kTorqueLimit_Nm = {176, 176, 110, 110, 110, 40, 40};
}  // namespace lbr_med7

// Each limit is symmetric: |x_j| <= limit_j.
struct JointLimits {
  JointVector position_rad, velocity_rad_s, acceleration_rad_s2, torque_Nm;
};

const JointLimits& lbr_med7_limits();

enum class JointCheck : std::uint8_t { kOk, kNotFinite, kOutOfRange };

// Result of a check: the first offending joint (0-based), or -1 when all are fine.
struct JointCheckResult {
  JointCheck status;
  int joint;
  bool ok() const { return status == JointCheck::kOk; }
};

// A joint held on its position or velocity limit by the MPC sits up to its constraint tolerance
// beyond it (rows met to 1e-11, then the plant's rounding: 4e-13 rad measured pressing a limit).
// The state checks accept that much and nothing a joint could travel: 1e-9 rad is 0.4 nm at the
// needle tip.
inline constexpr double kStateCheckSlack = 1e-9;  // rad for positions, rad/s for velocities

// NaN/inf are reported before range: a NaN never passes a check. |value_j| <= limit_j + slack.
JointCheckResult check_symmetric_limit(const JointVector& value, const JointVector& limit,
                                       double slack = 0.0);
// Position and velocity: with kStateCheckSlack; acceleration and torque: exact.
JointCheckResult check_position(const JointLimits& limits, const JointVector& q_rad);
JointCheckResult check_velocity(const JointLimits& limits, const JointVector& qd_rad_s);
JointCheckResult check_acceleration(const JointLimits& limits, const JointVector& qdd_rad_s2);
JointCheckResult check_torque(const JointLimits& limits, const JointVector& tau_Nm);

// Element-wise clamp to [-limit, limit] (a NaN entry becomes 0: never pass a NaN on).
JointVector clamp_symmetric(const JointVector& value, const JointVector& limit);

}  // namespace needle::robot
