#pragma once
// Tuning and plausibility bounds of the online reference generation.
//
// Gain: the closed-loop error obeys de/dt = -K e (exact pseudo-inverse). The horizon is
// integrated with Heun's method (explicit trapezoid) at h = Ts, whose error amplification per
// step for de/dt = -K e is g = 1 - K h + (K h)^2 / 2: |g| < 1 for 0 < K h < 2. K = 100 1/s gives
// K h = 0.5, g = 0.625 (more corrector iterations tend to the trapezoid, (1 - Kh/2)/(1 + Kh/2)
// = 0.6): an initial error decays by 1e-6 within the 30 steps of one horizon, far from the
// stability bound, and the second-order integration keeps the steady tracking error of a
// smooth 10 mm / 0.25 Hz motion in the nanometre range.
#include <Eigen/Core>

#include "firmware/robot/joint_limits.hpp"
#include "firmware/robot/types.hpp"

namespace needle::clik {

struct ClikParameters {
  double position_gain_1_s = 100.0;     // K for the position error (K Ts = 0.5)
  double orientation_gain_1_s = 100.0;  // K for the orientation error (rotation vector)
  // Posture feedback inside the null space: z = qd_path + Kn (q_path - q_r). It only acts in
  // (I - J+ J) and pulls the elbow back to the planned one; 0 gives the paper's pure qd_path.
  double nullspace_posture_gain_1_s = 2.0;

  // Damped least squares: lambda^2 = max_damping^2 (1 - (sigma_min / threshold)^2) below the
  // threshold, 0 above (so the solution is the exact pseudo-inverse on a healthy path; the
  // planner refuses paths whose sigma_min falls below its own, larger, threshold).
  double singular_value_threshold = 0.04;
  double max_damping = 0.04;
  // Corrector passes of the trapezoidal step (1 = Heun). Bounded, at most kMaxCorrectorIterations.
  int corrector_iterations = 1;

  // Feedback saturation: a larger error (e.g. after a re-start) is closed at bounded speed
  // (K * 1 mm = 0.1 m/s, K * 0.01 rad = 1 rad/s) instead of a jump to the velocity limits.
  double max_position_error_m = 0.001;
  double max_orientation_error_rad = 0.01;

  // Input plausibility: predictions and path samples outside these are rejected.
  double max_target_displacement_m = 0.05;
  double max_target_rotation_rad = 0.2;
  double max_target_speed_m_s = 0.25;
  double max_target_rotation_rate_rad_s = 1.0;
  double rotation_orthonormality_tolerance = 1e-6;

  // The planned goal (tip) position: the target's reference point the prediction is about.
  Eigen::Vector3d goal_position_m = Eigen::Vector3d::Zero();
  robot::Pose flange_to_tool{Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()};
  robot::JointLimits limits = robot::lbr_med7_limits();
  // The references stop this far inside each position limit (the MPC's rows stay a safety net,
  // inactive while the plant follows a reference held there). A start already inside the margin
  // is not pulled in; the references only never move further out.
  double position_limit_margin_rad = 1e-3;
};

inline constexpr int kMaxCorrectorIterations = 4;

// True when every field is finite and in its documented range (gains > 0, K Ts < 2, ...).
bool is_valid(const ClikParameters& parameters);

}  // namespace needle::clik
