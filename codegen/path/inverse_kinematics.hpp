#pragma once
// Numerical inverse kinematics of the LBR Med 7 tool pose (host side, planning only).
#include "firmware/robot/types.hpp"

namespace needle::path {

struct IkResult {
  bool converged = false;
  robot::JointVector q_rad = robot::JointVector::Zero();
  double position_error_m = 0.0;
  double orientation_error_rad = 0.0;
};

// Levenberg-Marquardt from `seed` to the tool pose `target` (joint limits NOT enforced, so a
// failure means the pose is out of reach, not out of the limits). Converged: |e_p| <= 1e-10 m
// and |e_o| <= 1e-10 rad.
IkResult solve_pose_ik(const robot::Pose& target, const robot::JointVector& seed,
                       const robot::Pose& flange_to_tool, int max_iterations = 300);

// Smallest singular value of the tool's geometric Jacobian (rows v [m/rad], w [rad/rad]).
double min_singular_value(const robot::JointVector& q_rad, const robot::Pose& flange_to_tool);

// Worst normalised distance to the position limits: min_j (1 - |q_j| / q_max_j), 1 at the middle.
double joint_limit_distance(const robot::JointVector& q_rad);

// The redundancy criterion (maximised): m(q) = min(sigma_min(J) / 0.1, d_lim(q) / 0.5).
// 0.1 is a healthy sigma_min for this arm with a needle, 0.5 a joint at half its range.
double configuration_quality(const robot::JointVector& q_rad, const robot::Pose& flange_to_tool);

// Moves q inside the self-motion manifold (tool pose kept to the IK tolerance) uphill on a
// smooth surrogate of the criterion, c(q) = ln det(J J^T) - 4 sum_j (q_j / q_max_j)^2 / 7
// (manipulability versus joint-limit distance), by projected gradient steps with re-projection.
robot::JointVector optimise_self_motion(const robot::JointVector& q_rad,
                                        const robot::Pose& flange_to_tool, int iterations = 60);

}  // namespace needle::path
