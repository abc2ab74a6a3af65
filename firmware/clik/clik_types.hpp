#pragma once
// Data exchanged by the online reference generation (CLIK over the MPC horizon).
//
// Horizon point k (k = 0..kHorizonSteps) lies k * kSamplePeriod_s after the horizon start.
// All Cartesian quantities are in the robot base frame, SI units.
#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "firmware/common/dimensions.hpp"
#include "firmware/robot/types.hpp"

namespace needle::clik {

using robot::JointVector;

// One sample of the planned path (codegen/path writes them at kSamplePeriod_s): the joint path
// and the planned needle-tip pose with its velocity (tool frame = flange_to_tool of the plan).
struct PathSample {
  JointVector q_rad;
  JointVector qd_rad_s;
  JointVector qdd_rad_s2;
  Eigen::Vector3d tool_position_m;
  Eigen::Matrix3d tool_rotation;
  Eigen::Vector3d tool_velocity_m_s;            // linear velocity of the tip
  Eigen::Vector3d tool_angular_velocity_rad_s;  // zero on the straight insertion
};

using PathWindow = std::array<PathSample, kHorizonPoints>;

// The GP's prediction of the target's motion relative to its pose at planning time, for every
// horizon point. Columns 0-2: displacement dp of the target's reference point (p_goal) [m];
// columns 3-5: rotation vector dtheta of the target [rad] (axis * angle, base frame, the
// target's rotation is R_target = exp([dtheta]x) R_target,planned). `rate` holds the time
// derivatives of `mean` (d(dp)/dt [m/s], d(dtheta)/dt [rad/s]).
inline constexpr int kMotionCoordinates = 6;
struct PredictedTargetMotion {
  Eigen::Matrix<double, kHorizonPoints, kMotionCoordinates> mean;
  Eigen::Matrix<double, kHorizonPoints, kMotionCoordinates> rate;
};

// The MPC's reference: x_r = (q_r, qd_r) per horizon point (rows), u_r = qdd_r per step.
// Column j is joint j's trajectory (contiguous, as the per-joint QPs read it).
// Consistent with the MPC's integrator chain: q_{k+1} = q_k + Ts qd_k + Ts^2/2 qdd_k and
// qd_{k+1} = qd_k + Ts qdd_k (the second holds exactly, the first to model_residual_rad).
struct HorizonReference {
  Eigen::Matrix<double, kHorizonPoints, kJoints> q_rad;
  Eigen::Matrix<double, kHorizonPoints, kJoints> qd_rad_s;
  Eigen::Matrix<double, kHorizonSteps, kJoints> qdd_rad_s2;
};

// Desired needle-tip pose and velocity (the composed Cartesian reference) at one point.
struct CartesianReference {
  Eigen::Vector3d position_m;
  Eigen::Matrix3d rotation;
  Eigen::Vector3d velocity_m_s;
  Eigen::Vector3d angular_velocity_rad_s;
};

enum class ClikStatus : std::uint8_t {
  kOk,            // tracked, no damping, no clamping
  kAccuracyLoss,  // damped, velocity scaled, position clamped or a joint locked: see diagnostics
  kInvalidInput,  // NaN/inf or out-of-range input: nothing was written, do not use the output
  kNotStarted,    // HorizonGenerator::generate before reset(): no start point
};

// What the generator did, per horizon point and in summary.
struct HorizonDiagnostics {
  // Pose error of fk(q_r) against the composed reference at each point (before saturation).
  std::array<double, kHorizonPoints> position_error_m;
  std::array<double, kHorizonPoints> orientation_error_rad;
  // Smallest singular value of the tool Jacobian at each point: exact at points 0 and N and
  // wherever damping was active; elsewhere the damping threshold, a certified lower bound
  // (J J^T - threshold^2 I was positive definite), to save the eigenvalue computation.
  std::array<double, kHorizonPoints> min_singular_value;
  std::array<double, kHorizonPoints> damping;  // lambda used at each point (0: exact J+)
  double max_position_error_m;
  double max_orientation_error_rad;
  double smallest_singular_value;  // over the exactly computed points
  double max_damping;
  // Largest Cartesian velocity the damped / scaled solution does not deliver:
  // |J qd_r - (v_d + K e)| (linear part m/s, angular part rad/s), zero when undamped.
  double max_linear_velocity_shortfall_m_s;
  double max_angular_velocity_shortfall_rad_s;
  // max |q_{k+1} - q_k - Ts/2 (qd_k + qd_{k+1})| over the horizon (MPC model consistency).
  double model_residual_rad;
  bool damped;
  bool velocity_scaled;
  bool position_clamped;
  // Most joints locked at one point: at their reference limit with an outward velocity, so held
  // there while the others take the task (ClikParameters::position_limit_margin_rad).
  int max_locked_joints;
  // Continuity with the previous horizon (HorizonGenerator only, else zero):
  // |q_r,0 - previous q_r,1|_inf, |qd_r,0 - previous qd_r,1|_inf, and how much the composed
  // reference at point 0 moved against the previous point 1 (what the new prediction changed).
  double start_jump_q_rad;
  double start_jump_qd_rad_s;
  double start_reference_change_m;
  double start_reference_change_rad;
};

}  // namespace needle::clik
