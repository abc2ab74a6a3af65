// Cortex-M7 self-test of the online reference generation: one horizon of CLIK closes a known
// 1 mm target displacement (exponential decay at K Ts = 0.5, known independently of the code),
// stays finite and reports damping at the q = 0 singularity, and rejects a NaN prediction.
// Calling the hot functions here makes the image's symbol check cover them.
#include <cmath>

#include "firmware/clik/clik_horizon.hpp"
#include "firmware/clik/path_window.hpp"
#include "firmware/robot/kinematics.hpp"
#include "firmware/target/cortex_m7/selftests.hpp"

namespace {

using namespace needle::clik;
using needle::robot::JointVector;

// Static: about 15 kB, kept off the 64 kB stack.
PathWindow g_window;
PredictedTargetMotion g_motion;
HorizonReference g_reference;
HorizonDiagnostics g_diagnostics;

bool check_closes_a_displacement(const ClikParameters& p, const JointVector& q) {
  g_window.fill(held_path_sample(q, p.flange_to_tool));
  g_motion.mean.setZero();
  g_motion.rate.setZero();
  g_motion.mean.col(0).setConstant(0.001);  // the target moved 1 mm along x
  if (generate_horizon(p, q, g_window, g_motion, g_reference, g_diagnostics) != ClikStatus::kOk)
    return false;
  if (!g_reference.q_rad.allFinite() || !g_reference.qd_rad_s.allFinite() ||
      !g_reference.qdd_rad_s2.allFinite())
    return false;
  // Heun at K Ts = 0.5: the error shrinks by 0.625 per step, 1 mm -> 7e-10 m after 30 steps.
  const needle::robot::Pose end =
      needle::robot::tool_pose(g_reference.q_rad.row(30).transpose(), p.flange_to_tool);
  const double error_m =
      (end.position_m - (g_window[30].tool_position_m + Eigen::Vector3d(0.001, 0.0, 0.0))).norm();
  const double error_at_10_m = g_diagnostics.position_error_m[10];
  return error_m < 1e-8 && error_at_10_m > 0.5 * 1e-3 * std::pow(0.625, 10) &&
         error_at_10_m < 2.0 * 1e-3 * std::pow(0.625, 10);
}

bool check_singular_pose_is_damped(const ClikParameters& p) {
  const JointVector q = JointVector::Zero();
  g_window.fill(held_path_sample(q, p.flange_to_tool));
  g_motion.mean.setZero();
  g_motion.rate.setZero();
  g_motion.rate.col(2).setConstant(0.01);  // 10 mm/s straight up: along the lost direction
  const ClikStatus status = generate_horizon(p, q, g_window, g_motion, g_reference, g_diagnostics);
  return status == ClikStatus::kAccuracyLoss && g_diagnostics.damped &&
         g_reference.qd_rad_s.allFinite() && g_diagnostics.max_linear_velocity_shortfall_m_s > 0.0;
}

bool check_nan_is_rejected(const ClikParameters& p, const JointVector& q) {
  g_window.fill(held_path_sample(q, p.flange_to_tool));
  g_motion.mean.setZero();
  g_motion.rate.setZero();
  g_motion.mean(12, 4) = std::nan("");
  return generate_horizon(p, q, g_window, g_motion, g_reference, g_diagnostics) ==
         ClikStatus::kInvalidInput;
}

}  // namespace

bool selftest_clik() {
  const double deg = needle::robot::kPi / 180.0;
  JointVector q;
  q << 4.1 * deg, 42.8 * deg, 0.4 * deg, -60.4 * deg, 0.3 * deg, 84.7 * deg, 4.4 * deg;
  ClikParameters p;
  p.flange_to_tool =
      needle::robot::Pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.2)};
  p.goal_position_m = needle::robot::tool_pose(q, p.flange_to_tool).position_m;
  return check_closes_a_displacement(p, q) && check_singular_pose_is_damped(p) &&
         check_nan_is_rejected(p, q);
}
