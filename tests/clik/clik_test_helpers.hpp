#pragma once
// Shared helpers of the CLIK and planner tests: planned paths (planned once per binary), a
// known target motion with exact derivatives, and the desired tip pose computed independently
// of firmware/clik (Eigen::AngleAxisd for the exponential map).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "codegen/path/path_planner.hpp"
#include "firmware/clik/clik_horizon.hpp"
#include "firmware/clik/path_window.hpp"
#include "firmware/robot/kinematics.hpp"

namespace needle::clik::test {

inline constexpr double kDeg = robot::kPi / 180.0;

// The default intervention of codegen/path/default_intervention.json (kept in step by
// test_path_file.cpp, which plans the file itself), with a shorter approach.
inline path::Intervention default_intervention() {
  path::Intervention in;
  in.goal_tip_position_m = Eigen::Vector3d(0.60, 0.05, 0.12);
  in.needle_axis = Eigen::Vector3d(-0.139, 0.0, -0.990);
  in.approach_duration_s = 4.0;
  in.home_q_rad << 0.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0;
  in.home_q_rad *= kDeg;
  in.flange_to_tip = robot::Pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.20)};
  return in;
}

// The needle pointing exactly down: its ZYX angle C sits on the +-pi wrap.
inline path::Intervention straight_down_intervention() {
  path::Intervention in = default_intervention();
  in.needle_axis = Eigen::Vector3d(0.0, 0.0, -1.0);
  in.needle_roll_rad = 0.0;
  return in;
}

inline const path::PlannedPath& planned(const path::Intervention& in) {
  const path::PlanResult result = path::plan_path(in);
  EXPECT_TRUE(result.ok()) << result.reason;
  static std::vector<path::PlannedPath> keep;  // stable storage for the returned reference
  keep.reserve(8);
  keep.push_back(result.path);
  return keep.back();
}

inline const path::PlannedPath& default_path() {
  static const path::PlannedPath& path = planned(default_intervention());
  return path;
}
inline const path::PlannedPath& straight_down_path() {
  static const path::PlannedPath& path = planned(straight_down_intervention());
  return path;
}

inline std::size_t first_sample_of(const path::PlannedPath& path, path::Phase phase) {
  for (std::size_t i = 0; i < path.phases.size(); ++i)
    if (path.phases[i] == phase) return i;
  return path.phases.size();
}

// Breathing-like target motion: 10 mm and 0.5 deg amplitude at 0.25 Hz, axes out of phase.
struct SinusoidalMotion {
  double frequency_hz = 0.25;
  Eigen::Vector3d displacement_amplitude_m{0.006, 0.0, 0.008};          // |.| = 10 mm
  Eigen::Vector3d rotation_amplitude_rad{0.3 * kDeg, 0.0, 0.4 * kDeg};  // |.| = 0.5 deg
  Eigen::Vector3d displacement_phase_rad{0.0, 0.0, 0.7};
  Eigen::Vector3d rotation_phase_rad{0.4, 0.0, 1.1};
  double scale = 1.0;  // 0 switches the motion off

  Eigen::Matrix<double, 6, 1> mean(double t) const {
    const double w = 2.0 * robot::kPi * frequency_hz;
    Eigen::Matrix<double, 6, 1> m;
    for (int i = 0; i < 3; ++i) {
      m(i) = scale * displacement_amplitude_m(i) * std::sin(w * t + displacement_phase_rad(i));
      m(3 + i) = scale * rotation_amplitude_rad(i) * std::sin(w * t + rotation_phase_rad(i));
    }
    return m;
  }
  Eigen::Matrix<double, 6, 1> rate(double t) const {
    const double w = 2.0 * robot::kPi * frequency_hz;
    Eigen::Matrix<double, 6, 1> r;
    for (int i = 0; i < 3; ++i) {
      r(i) = scale * displacement_amplitude_m(i) * w * std::cos(w * t + displacement_phase_rad(i));
      r(3 + i) = scale * rotation_amplitude_rad(i) * w * std::cos(w * t + rotation_phase_rad(i));
    }
    return r;
  }
  void fill(double t0, PredictedTargetMotion& out) const {
    for (int k = 0; k < kHorizonPoints; ++k) {
      out.mean.row(k) = mean(t0 + k * kSamplePeriod_s).transpose();
      out.rate.row(k) = rate(t0 + k * kSamplePeriod_s).transpose();
    }
  }
};

// The target's rigid displacement applied to a planned tip pose, computed without firmware/clik.
inline robot::Pose expected_tip_pose(const PathSample& path_sample, const Eigen::Vector3d& goal,
                                     const Eigen::Matrix<double, 6, 1>& mean) {
  const Eigen::Vector3d theta = mean.tail<3>();
  const Eigen::Matrix3d r =
      theta.norm() > 0.0 ? Eigen::AngleAxisd(theta.norm(), theta.normalized()).toRotationMatrix()
                         : Eigen::Matrix3d::Identity();
  return robot::Pose{r * path_sample.tool_rotation,
                     goal + mean.head<3>() + r * (path_sample.tool_position_m - goal)};
}

inline ClikParameters parameters_for(const path::PlannedPath& path) {
  ClikParameters p;
  p.goal_position_m = path.goal_position_m;
  p.flange_to_tool = path.flange_to_tip;
  return p;
}

// A path window holding the tool at its pose at q: every sample at q, at rest.
inline PathWindow held_window(const robot::JointVector& q, const robot::Pose& flange_to_tool) {
  PathWindow window;
  window.fill(held_path_sample(q, flange_to_tool));
  return window;
}

inline double rotation_angle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle();
}

}  // namespace needle::clik::test
