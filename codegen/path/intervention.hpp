#pragma once
// What the intervention planning hands to the path planner, and the planner's safety margins.
// All in the robot base frame, SI units.
#include <Eigen/Core>
#include <optional>

#include "firmware/robot/types.hpp"

namespace needle::path {

struct Intervention {
  Eigen::Vector3d goal_tip_position_m =
      Eigen::Vector3d::Zero();  // p_goal: needle tip at the target
  Eigen::Vector3d needle_axis =
      -Eigen::Vector3d::UnitZ();       // direction the tip advances (normalised on use)
  double insertion_depth_m = 0.10;     // entry = goal - depth * axis
  double insertion_speed_m_s = 0.005;  // cruise feed speed
  double speed_ramp_s = 1.0;           // C2 start and stop ramps of the feed
  double approach_duration_s = 8.0;    // home -> entry (joint-space quintic)
  double dwell_at_entry_s = 1.0;       // at rest on the entry pose before the feed
  double dwell_at_goal_s = 0.5;        // at rest at the goal after the feed
  robot::JointVector home_q_rad = robot::JointVector::Zero();
  robot::Pose flange_to_tip{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.2)};
  // Rotation of the needle frame about its own axis; empty: the planner chooses it.
  std::optional<double> needle_roll_rad;
};

struct PlannerMargins {
  double position_margin_rad = 5.0 * robot::kPi / 180.0;  // |q| <= q_max - margin
  double velocity_fraction = 0.5;      // |qd| <= fraction * qd_max (headroom for compensation)
  double acceleration_fraction = 0.5;  // |qdd| <= fraction * qdd_max
  // Refuse if the tool Jacobian's smallest singular value falls below this anywhere on the path.
  // Larger than the firmware's damping threshold (0.04), so the planned path never needs damping.
  double min_singular_value = 0.06;
};

}  // namespace needle::path
