#pragma once
// Composition of the Cartesian reference: the planned needle-tip pose displaced by the
// predicted rigid motion of the target.
//
// The target moves rigidly about its reference point p_goal: a point x fixed to the target goes
// to p_goal + dp + R_d (x - p_goal), with R_d = exp([dtheta]x). The needle must move with it:
//   R   = R_d R_path
//   p   = p_goal + dp + R_d (p_path - p_goal)
//   w_d = J_l(dtheta) d(dtheta)/dt                       (angular velocity of the target)
//   v   = d(dp)/dt + w_d x (R_d (p_path - p_goal)) + R_d v_path
//   w   = w_d + R_d w_path
// J_l is the left Jacobian of SO(3) (exact, not the small-angle approximation).
#include <Eigen/Core>

#include "firmware/clik/clik_types.hpp"

namespace needle::clik {

// exp([v]x): rotation by |v| about v / |v| (Rodrigues; series near zero).
Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& rotation_vector_rad);

// Left Jacobian of SO(3): d/dt exp([theta]x) exp([theta]x)^T = [J_l(theta) dtheta/dt]x.
Eigen::Matrix3d so3_left_jacobian(const Eigen::Vector3d& rotation_vector_rad);

// The displaced reference at one point. motion_mean / motion_rate: (dp, dtheta) and their rates.
CartesianReference compose_reference(const PathSample& path, const Eigen::Vector3d& goal_position_m,
                                     const Eigen::Matrix<double, 6, 1>& motion_mean,
                                     const Eigen::Matrix<double, 6, 1>& motion_rate);

}  // namespace needle::clik
