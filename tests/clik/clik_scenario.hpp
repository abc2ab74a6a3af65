#pragma once
// A fixed, heap-free CLIK scenario for the benchmark and the instruction-budget driver: the
// default plan's entry configuration, a 5 mm/s feed along the needle and a breathing-like
// prediction. (Cost does not depend on the numbers, only on the path being non-singular.)
#include <cmath>

#include "firmware/clik/clik_horizon.hpp"
#include "firmware/robot/kinematics.hpp"

namespace needle::clik::scenario {

inline robot::JointVector entry_q_rad() {
  robot::JointVector q;
  q << 4.1, 42.8, 0.4, -60.4, 0.3, 84.7, 4.4;
  return q * (robot::kPi / 180.0);
}

inline robot::Pose needle_tool() {
  return robot::Pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.2)};
}

inline void fill_window(double t0_s, PathWindow& window) {
  const robot::Pose entry = robot::tool_pose(entry_q_rad(), needle_tool());
  const Eigen::Vector3d axis = entry.rotation.col(2);
  constexpr double kSpeed_m_s = 0.005;
  for (int k = 0; k < kHorizonPoints; ++k) {
    PathSample& s = window[static_cast<std::size_t>(k)];
    s.q_rad = entry_q_rad();
    s.qd_rad_s.setZero();
    s.qdd_rad_s2.setZero();
    s.tool_rotation = entry.rotation;
    s.tool_position_m = entry.position_m + (t0_s + k * kSamplePeriod_s) * kSpeed_m_s * axis;
    s.tool_velocity_m_s = kSpeed_m_s * axis;
    s.tool_angular_velocity_rad_s.setZero();
  }
}

inline void fill_motion(double t0_s, PredictedTargetMotion& motion) {
  const double w = 2.0 * robot::kPi * 0.25;
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double t = t0_s + k * kSamplePeriod_s;
    for (int i = 0; i < 3; ++i) {
      motion.mean(k, i) = 0.006 * std::sin(w * t + i);
      motion.rate(k, i) = 0.006 * w * std::cos(w * t + i);
      motion.mean(k, 3 + i) = 0.005 * std::sin(w * t + 2 * i);
      motion.rate(k, 3 + i) = 0.005 * w * std::cos(w * t + 2 * i);
    }
  }
}

inline ClikParameters parameters() {
  ClikParameters p;
  p.flange_to_tool = needle_tool();
  p.goal_position_m = robot::tool_pose(entry_q_rad(), needle_tool()).position_m;
  return p;
}

}  // namespace needle::clik::scenario
