#pragma once
// Runs the HorizonGenerator cycle by cycle along a planned path under a known target motion and
// measures fk(q_r) against the independently computed desired pose at every horizon point.
#include <algorithm>

#include "tests/clik/clik_test_helpers.hpp"

namespace needle::clik::test {

struct RunSummary {
  int cycles = 0;
  double max_position_error_m = 0.0;  // after the transient, all horizon points
  double max_orientation_error_rad = 0.0;
  double max_position_ratio = 0.0;       // max |q_r| / q_max
  double max_velocity_ratio = 0.0;       // max |qd_r| / qd_max
  double max_joint_deviation_rad = 0.0;  // max |q_r - q_path| (elbow stays near the plan)
  double max_start_jump_q_rad = 0.0;
  double max_start_jump_qd_rad_s = 0.0;
  double max_qd_step_rad_s = 0.0;  // max |qd_r,k+1 - qd_r,k| within a horizon, after the transient
  double max_model_residual_rad = 0.0;  // after the transient
  double smallest_singular_value = 1e300;
  bool any_accuracy_loss = false;  // after the transient
  bool any_invalid = false;
  bool all_finite = true;
  std::vector<robot::JointVector> first_points;  // q_r,0 per cycle
  std::vector<robot::Pose> first_poses;          // fk(q_r,0) per cycle
};

inline RunSummary run_cycles(const path::PlannedPath& path, std::size_t first_sample,
                             std::size_t cycles, const SinusoidalMotion& motion,
                             const ClikParameters& parameters, int transient_cycles,
                             const robot::JointVector* start = nullptr) {
  RunSummary summary;
  HorizonGenerator generator(parameters);
  EXPECT_TRUE(generator.reset(start ? *start : path.samples[first_sample].q_rad));
  PathWindow window;
  PredictedTargetMotion prediction;
  HorizonReference reference;
  HorizonDiagnostics diagnostics;
  const robot::JointLimits& limits = robot::lbr_med7_limits();
  for (std::size_t n = 0; n < cycles; ++n) {
    const double t = double(n) * kSamplePeriod_s;
    EXPECT_TRUE(
        fill_path_window(path.samples.data(), path.samples.size(), first_sample + n, window));
    motion.fill(t, prediction);
    const ClikStatus status = generator.generate(window, prediction, reference, diagnostics);
    summary.any_invalid = summary.any_invalid || status == ClikStatus::kInvalidInput ||
                          status == ClikStatus::kNotStarted;
    if (summary.any_invalid) break;
    if (int(n) >= transient_cycles)
      summary.any_accuracy_loss = summary.any_accuracy_loss || status == ClikStatus::kAccuracyLoss;
    summary.all_finite = summary.all_finite && reference.q_rad.allFinite() &&
                         reference.qd_rad_s.allFinite() && reference.qdd_rad_s2.allFinite();
    ++summary.cycles;
    summary.max_start_jump_q_rad =
        std::max(summary.max_start_jump_q_rad, diagnostics.start_jump_q_rad);
    summary.max_start_jump_qd_rad_s =
        std::max(summary.max_start_jump_qd_rad_s, diagnostics.start_jump_qd_rad_s);
    if (int(n) >= transient_cycles)
      summary.max_model_residual_rad =
          std::max(summary.max_model_residual_rad, diagnostics.model_residual_rad);
    summary.smallest_singular_value =
        std::min(summary.smallest_singular_value, diagnostics.smallest_singular_value);
    summary.first_points.push_back(reference.q_rad.row(0).transpose());
    summary.first_poses.push_back(
        robot::tool_pose(reference.q_rad.row(0).transpose(), parameters.flange_to_tool));
    for (int k = 0; k < kHorizonPoints; ++k) {
      const robot::JointVector q = reference.q_rad.row(k).transpose();
      const robot::JointVector qd = reference.qd_rad_s.row(k).transpose();
      summary.max_position_ratio = std::max(
          summary.max_position_ratio, q.cwiseQuotient(limits.position_rad).cwiseAbs().maxCoeff());
      summary.max_velocity_ratio =
          std::max(summary.max_velocity_ratio,
                   qd.cwiseQuotient(limits.velocity_rad_s).cwiseAbs().maxCoeff());
      summary.max_joint_deviation_rad =
          std::max(summary.max_joint_deviation_rad,
                   (q - window[std::size_t(k)].q_rad).cwiseAbs().maxCoeff());
      if (int(n) < transient_cycles) continue;
      if (k > 0)
        summary.max_qd_step_rad_s = std::max(
            summary.max_qd_step_rad_s,
            (reference.qd_rad_s.row(k) - reference.qd_rad_s.row(k - 1)).cwiseAbs().maxCoeff());
      const robot::Pose expected = expected_tip_pose(
          window[std::size_t(k)], parameters.goal_position_m, motion.mean(t + k * kSamplePeriod_s));
      const robot::Pose actual = robot::tool_pose(q, parameters.flange_to_tool);
      summary.max_position_error_m =
          std::max(summary.max_position_error_m, (actual.position_m - expected.position_m).norm());
      summary.max_orientation_error_rad = std::max(
          summary.max_orientation_error_rad, rotation_angle(expected.rotation, actual.rotation));
    }
  }
  return summary;
}

// Whole-insertion runs take ~1 min of Eigen at -O0: optimised builds (release, aarch64 under
// qemu) run the whole insertion, debug builds three 1.5 s windows (ramp-up, mid-feed, ramp-down
// and stop), each started afresh.
struct Segment {
  std::size_t first, cycles;
};
inline std::vector<Segment> insertion_segments(const path::PlannedPath& path) {
  const std::size_t first = first_sample_of(path, path::Phase::kDwellAtEntry);
  const std::size_t total = path.samples.size() - first;
#ifdef NDEBUG
  return {{first, total}};
#else
  const std::size_t window = 300;
  return {{first, window}, {first + total / 2, window}, {path.samples.size() - window, window}};
#endif
}

inline RunSummary merge(const RunSummary& a, const RunSummary& b) {
  RunSummary m = a;
  m.cycles += b.cycles;
  m.max_position_error_m = std::max(a.max_position_error_m, b.max_position_error_m);
  m.max_orientation_error_rad = std::max(a.max_orientation_error_rad, b.max_orientation_error_rad);
  m.max_position_ratio = std::max(a.max_position_ratio, b.max_position_ratio);
  m.max_velocity_ratio = std::max(a.max_velocity_ratio, b.max_velocity_ratio);
  m.max_joint_deviation_rad = std::max(a.max_joint_deviation_rad, b.max_joint_deviation_rad);
  m.max_start_jump_q_rad = std::max(a.max_start_jump_q_rad, b.max_start_jump_q_rad);
  m.max_start_jump_qd_rad_s = std::max(a.max_start_jump_qd_rad_s, b.max_start_jump_qd_rad_s);
  m.max_qd_step_rad_s = std::max(a.max_qd_step_rad_s, b.max_qd_step_rad_s);
  m.max_model_residual_rad = std::max(a.max_model_residual_rad, b.max_model_residual_rad);
  m.smallest_singular_value = std::min(a.smallest_singular_value, b.smallest_singular_value);
  m.any_accuracy_loss = a.any_accuracy_loss || b.any_accuracy_loss;
  m.any_invalid = a.any_invalid || b.any_invalid;
  m.all_finite = a.all_finite && b.all_finite;
  return m;
}

inline RunSummary run_insertion(const path::PlannedPath& path, const SinusoidalMotion& motion,
                                const ClikParameters& parameters, int transient_cycles,
                                std::size_t& expected_cycles) {
  RunSummary total;
  expected_cycles = 0;
  for (const Segment& segment : insertion_segments(path)) {
    total = merge(total, run_cycles(path, segment.first, segment.cycles, motion, parameters,
                                    transient_cycles));
    expected_cycles += segment.cycles;
  }
  return total;
}

}  // namespace needle::clik::test
