#pragma once
// Forward kinematics and Jacobians of the LBR Med 7 R800 (DH table in dh_parameters.hpp).
// All results are in the robot base frame. q_rad is not range-checked here: validate joint
// states (joint_limits.hpp) and tool transforms (is_valid_pose) before using them.
#include "firmware/robot/pose.hpp"
#include "firmware/robot/rotation.hpp"
#include "firmware/robot/types.hpp"

namespace needle::robot {

// Flange (media flange, DH frame 7) pose in the base frame. At q = 0: identity rotation,
// position (0, 0, 1.266) m.
Pose flange_pose(const JointVector& q_rad);

// Tool (e.g. needle tip) pose: flange_pose(q) * flange_to_tool.
Pose tool_pose(const JointVector& q_rad, const Pose& flange_to_tool);

// Geometric Jacobian of the tool frame: rows 0-2 linear velocity of the tool origin, rows 3-5
// angular velocity, both in the base frame.
Jacobian geometric_jacobian(const JointVector& q_rad, const Pose& flange_to_tool);

// Analytic Jacobian for the tool's position and KUKA A, B, C angles (ZYX, see rotation.hpp):
// rows 0-2 as the geometric Jacobian, rows 3-5 d(A, B, C)/dq = E^-1(A, B) * J_omega.
// At gimbal lock (B = +-pi/2) the rows 3-5 are large but finite (see kZyxGimbalCosineMin).
Jacobian analytic_jacobian_zyx(const JointVector& q_rad, const Pose& flange_to_tool);

// Tool pose and geometric Jacobian from one kinematic pass (for loops that need both).
struct ToolKinematics {
  Pose pose;
  Jacobian geometric_jacobian;
};
ToolKinematics tool_kinematics(const JointVector& q_rad, const Pose& flange_to_tool);

}  // namespace needle::robot
