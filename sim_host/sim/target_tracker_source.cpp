#include "sim_host/sim/target_tracker_source.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "firmware/robot/pose.hpp"
#include "firmware/robot/rotation.hpp"

namespace needle::sim {
namespace {

constexpr double kDeg = robot::kPi / 180.0;

Eigen::Quaterniond relative_rotation(const codegen::Trace& trace, std::size_t row) {
  if (!trace.has_angles) return Eigen::Quaterniond::Identity();
  const auto& abc = trace.abc_deg[row];
  return Eigen::Quaterniond(
      robot::rotation_from_euler_zyx_abc(Eigen::Vector3d(abc[0], abc[1], abc[2]) * kDeg));
}

Eigen::Vector3d displacement_m(const codegen::Trace& trace, std::size_t row) {
  const auto& p = trace.position_mm[row];
  return Eigen::Vector3d(p[0], p[1], p[2]) * 1e-3;
}

}  // namespace

codegen::Trace synthetic_relative_motion(BreathingConfig breathing, double duration_s,
                                         double rate_hz) {
  breathing.duration_s = duration_s;
  breathing.sample_rate_hz = rate_hz;
  breathing.timestamp_jitter_s = 0.0;
  breathing.dropout_probability = 0.0;
  breathing.noise_sd_mm = 0.0;
  breathing.angle_noise_sd_deg = 0.0;
  breathing.with_angles = true;
  breathing.base_abc_deg = {0.0, 0.0, 0.0};
  return generate_breathing(breathing).truth;
}

TargetTrackerSource::TargetTrackerSource(codegen::Trace relative_motion, const robot::Pose& goal,
                                         TrackerMeasurementConfig config)
    : motion_(std::move(relative_motion)),
      goal_(goal),
      config_(std::move(config)),
      rng_(config_.seed),
      fault_rng_(config_.seed * 0x9E3779B97F4A7C15ull + 0x51) {
  if (motion_.size() == 0)
    throw std::invalid_argument("tracker source: the motion trace has no rows");
  if (!robot::is_valid_pose(goal_))
    throw std::invalid_argument("tracker source: the goal pose is not a valid rigid transform");
  const TrackerMeasurementConfig& c = config_;
  if (!(c.rate_hz > 0.0 && c.rate_hz <= 1000.0))
    throw std::invalid_argument("tracker source: rate_hz must be in (0, 1000]");
  if (!(c.latency_s >= 0.0 && c.latency_s <= 1.0))
    throw std::invalid_argument("tracker source: latency_s must be in [0, 1]");
  if (!(c.noise_sd_m >= 0.0) || !(c.angle_noise_sd_rad >= 0.0))
    throw std::invalid_argument("tracker source: noise must be >= 0");
  if (!(c.dropout_probability >= 0.0 && c.dropout_probability < 1.0)) {
    throw std::invalid_argument("tracker source: dropout_probability must be in [0, 1)");
  }
  for (const OcclusionWindow& w : c.occlusions) {
    if (!(w.duration_s > 0.0) || !std::isfinite(w.start_s))
      throw std::invalid_argument("tracker source: bad occlusion window");
  }
  for (const TrackerFault& f : c.faults) check_tracker_fault(f);
}

robot::Pose TargetTrackerSource::truth_pose(double t_s) const {
  const std::vector<double>& t = motion_.t_s;
  Eigen::Vector3d d;
  Eigen::Quaterniond r;
  if (t_s <= t.front() || t.size() == 1) {
    d = displacement_m(motion_, 0);
    r = relative_rotation(motion_, 0);
  } else if (t_s >= t.back()) {
    d = displacement_m(motion_, t.size() - 1);
    r = relative_rotation(motion_, t.size() - 1);
  } else {
    const auto upper =
        static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), t_s) - t.begin());
    const std::size_t lower = upper - 1;
    const double f = (t_s - t[lower]) / (t[upper] - t[lower]);
    d = (1.0 - f) * displacement_m(motion_, lower) + f * displacement_m(motion_, upper);
    r = relative_rotation(motion_, lower).slerp(f, relative_rotation(motion_, upper));
  }
  robot::Pose p;
  p.position_m = goal_.position_m + d + cough_displacement_m(config_.faults, t_s);
  p.rotation = r.toRotationMatrix() * goal_.rotation;
  return p;
}

TrackerPose TargetTrackerSource::pose(double t_s) {
  if (t_s > motion_.t_s.back()) ++beyond_;
  Sample s{t_s, truth_pose(t_s), false, false};
  for (const OcclusionWindow& w : config_.occlusions) s.occluded = s.occluded || w.contains(t_s);
  // One uniform draw per sample, occluded or not, so occlusions do not shift the dropout pattern.
  s.lost = unit_(rng_) < config_.dropout_probability && !s.occluded;
  const MeasurementFaults mf = measurement_faults(config_.faults, t_s, fault_rng_);
  TrackerPose out;
  out.repeat_previous = mf.repeat_previous;
  out.timestamp_shift_s = mf.timestamp_shift_s;
  if (s.lost) {
    ++lost_;
    out.lost = true;
  } else if (s.occluded) {
    ++occluded_;
    out.valid = false;
    out.fit_rms_m = 0.0;
  } else {
    Eigen::Vector3d position = s.truth.position_m + mf.position_offset_m;
    s.outlier = mf.outlier;
    if (mf.outlier) ++outliers_;
    for (int a = 0; a < 3; ++a) position(a) += config_.noise_sd_m * normal_(rng_);
    Eigen::Vector3d rotation_noise;
    for (int a = 0; a < 3; ++a) rotation_noise(a) = config_.angle_noise_sd_rad * normal_(rng_);
    Eigen::Matrix3d rotation = s.truth.rotation;
    if (rotation_noise.norm() > 0.0) {
      rotation =
          Eigen::AngleAxisd(rotation_noise.norm(), rotation_noise.normalized()).toRotationMatrix() *
          rotation;
    }
    Eigen::Quaterniond q(rotation);
    q.normalize();
    if (q.w() < 0.0) q.coeffs() *= -1.0;  // one hemisphere: w >= 0
    out.position_m = {position.x(), position.y(), position.z()};
    out.quaternion_wxyz = {q.w(), q.x(), q.y(), q.z()};
    out.fit_rms_m = config_.fit_rms_m;
  }
  s.faulty = mf.outlier || mf.repeat_previous || mf.timestamp_shift_s != 0.0 ||
             !mf.position_offset_m.isZero(0.0);
  samples_.push_back(s);
  return out;
}

codegen::Trace TargetTrackerSource::truth_trace() const {
  codegen::Trace trace;
  trace.has_angles = true;
  trace.comments.push_back(
      "lbr_sim tracker truth: noise-free target pose in the robot base frame at every tracker time "
      "stamp");
  trace.comments.push_back(
      "(lost and occluded samples included); A, B, C = KUKA ZYX angles of the absolute rotation");
  trace.comments.push_back("goal p_goal: " + std::to_string(goal_.position_m.x()) + ", " +
                           std::to_string(goal_.position_m.y()) + ", " +
                           std::to_string(goal_.position_m.z()) + " m");
  for (const Sample& s : samples_) {
    trace.t_s.push_back(s.t_s);
    trace.position_mm.push_back(
        {s.truth.position_m.x() * 1e3, s.truth.position_m.y() * 1e3, s.truth.position_m.z() * 1e3});
    const Eigen::Vector3d abc = robot::euler_zyx_abc_rad(s.truth.rotation) / kDeg;
    trace.abc_deg.push_back({abc.x(), abc.y(), abc.z()});
  }
  return trace;
}

void TargetTrackerSource::write_truth(const std::string& path) const {
  codegen::write_trace_file(truth_trace(), path);
}

}  // namespace needle::sim
