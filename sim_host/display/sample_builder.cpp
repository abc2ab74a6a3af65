#include "sim_host/display/sample_builder.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>

#include "firmware/clik/target_motion.hpp"
#include "firmware/gp/pose_coordinates.hpp"
#include "firmware/robot/joint_limits.hpp"
#include "firmware/robot/rotation.hpp"

namespace needle::display {
namespace {

constexpr double kRadToDeg = 180.0 / robot::kPi;

std::int64_t realtime_ms() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);  // the browser's Date.now() clock
  return static_cast<std::int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1000000;
}

}  // namespace

SampleBuilder::SampleBuilder(const std::vector<clik::PathSample>& path,
                             const Eigen::Vector3d& goal_position_m, std::size_t insertion_start,
                             std::size_t insertion_end)
    : path_(path),
      goal_position_m_(goal_position_m),
      entry_m_(Eigen::Vector3d::Zero()),
      axis_(Eigen::Vector3d::UnitZ()) {
  if (!path_.empty()) {
    const std::size_t s = std::min(insertion_start, path_.size() - 1);
    const std::size_t e = std::min(insertion_end, path_.size() - 1);
    entry_m_ = path_[s].tool_position_m;
    const Eigen::Vector3d d = path_[e].tool_position_m - entry_m_;
    if (d.norm() > 1e-9) axis_ = d.normalized();
  }
}

DisplaySample SampleBuilder::build(const control::Telemetry& tel, double truth_t_s,
                                   const sim::TargetTrackerSource* truth,
                                   const control::BusHealth& bus) const {
  DisplaySample s;
  s.cycle = tel.cycle;
  s.t_s = tel.t_s;
  s.truth_t_s = truth_t_s;
  s.publish_wall_ms = realtime_ms();
  s.mode = static_cast<std::uint8_t>(tel.mode);
  s.reason = static_cast<std::uint8_t>(tel.reason);
  s.follow_prediction = tel.follow_prediction;
  s.gp_ready = tel.gp_ready;
  s.prediction_valid = tel.prediction_valid;
  s.new_sample = tel.new_sample;
  s.err_ref_mm = tel.tip_error_vs_reference_m * 1e3;
  s.err_ref_deg = tel.tip_error_vs_reference_rad * kRadToDeg;

  // Depth: the reference's planned depth, and the tip's (reference + its error along the axis).
  if (!path_.empty()) {
    const std::size_t index = std::min(tel.reference_path_index, path_.size() - 1);
    const double plan_m = std::max(0.0, (path_[index].tool_position_m - entry_m_).dot(axis_));
    s.depth_plan_mm = plan_m * 1e3;
    s.depth_mm = (plan_m + (tel.tip_position_m - tel.reference_position_m).dot(axis_)) * 1e3;
  }

  // Truth as the run recorder scores it: the noise-free target composed with the path sample.
  if (truth != nullptr && !path_.empty()) {
    const robot::Pose target = truth->truth_pose(truth_t_s);
    const robot::Pose& goal = truth->goal();
    gp::Coordinates motion_si;
    motion_si.head<3>() = target.position_m - goal.position_m;
    motion_si.tail<3>() =
        gp::rotation_vector_deg(target.rotation * goal.rotation.transpose()) * (robot::kPi / 180.0);
    const std::size_t index = std::min(tel.reference_path_index, path_.size() - 1);
    const clik::CartesianReference tip =
        clik::compose_reference(path_[index], goal_position_m_, motion_si, gp::Coordinates::Zero());
    s.err_truth_mm = (tel.tip_position_m - tip.position_m).norm() * 1e3;
    s.err_truth_deg =
        robot::orientation_error_rad(tip.rotation, tel.tip_rotation).norm() * kRadToDeg;
    for (int a = 0; a < 3; ++a) s.truth_motion_mm[a] = motion_si(a) * 1e3;
  }

  for (int a = 0; a < 3; ++a) {
    s.measured_mm[a] = tel.last_measurement(a);
    s.prediction_mm[a] = tel.prediction_150ms(a);
    s.prediction_std_mm[a] = tel.prediction_150ms_band_sd(a);  // the calibrated band
  }
  s.prediction_target_t_s = tel.prediction_target_t_s;
  s.innovation = tel.max_abs_innovation;
  s.tracking_age_cycles = tel.tracking_age_cycles;
  s.tracker_samples = tel.tracker_samples;
  s.tracker_accepted = tel.tracker_accepted;
  s.bus_off = bus.bus_off;
  s.heartbeat_lost = bus.heartbeat_lost;
  s.drive_emergency = bus.drive_emergency;
  s.frames_lost = bus.frames_lost;
  for (int j = 0; j < kJoints; ++j)
    s.joint_margin_deg[j] = (robot::lbr_med7::kPositionLimit_rad[static_cast<std::size_t>(j)] -
                             std::fabs(tel.q_rad(j))) *
                            kRadToDeg;
  s.mpc_iterations = tel.mpc_iterations;
  s.step_us = static_cast<double>(tel.total_ns) * 1e-3;
  return s;
}

}  // namespace needle::display
