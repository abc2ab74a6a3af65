#pragma once
// The optical tracker's view of the breathing target, as a TrackerSource for the tracker node.
//
// Motion: the target's noise-free displacement relative to the goal pose p_goal, as a motion
// trace (project trace format: x_mm, y_mm, z_mm in the base frame, and optionally A, B, C in deg
// of the relative rotation R_rel), either synthetic (sim_host/motion's Lujan generator, sampled
// at 1 kHz) or a replayed trace file. Between rows it is interpolated (positions linearly,
// rotations by slerp); before the first row it holds the first, after the last the last.
// The target pose in the tracker/robot base frame: p = p_goal + d, R = R_rel R_goal
// (firmware/gp/pose_coordinates.hpp uses the same R_rel = R R_goal^T).
//
// Measurement: a sample with tracker time stamp t (the node asks at t = k / rate) is published
// at the first SYNC at or after t + latency; it carries white position noise (sd per axis),
// rotation noise (a random rotation vector, sd per axis), is lost with the dropout probability
// (nothing on the bus, its sequence number consumed), and inside a scheduled occlusion window
// it is sent flagged invalid (marker not visible), with a zero pose.
// Tracker faults (tracker_faults.hpp: outliers, marker swap, frozen stream, time stamps going
// backwards, and the patient's cough, which is true motion) act on the samples stamped in their
// windows; their draws come from a stream of their own, so the noise and dropouts of a run are
// the same with and without them.
// Every sample's noise-free truth is kept (samples()) and can be written in the trace format.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "codegen/trace/trace.hpp"
#include "firmware/robot/types.hpp"
#include "sim_host/motion/breathing_motion.hpp"
#include "sim_host/nodes/tracker_node.hpp"
#include "sim_host/sim/tracker_faults.hpp"

namespace needle::sim {

struct OcclusionWindow {
  double start_s = 0.0;
  double duration_s = 0.0;
  bool contains(double t_s) const { return t_s >= start_s && t_s < start_s + duration_s; }
};

struct TrackerMeasurementConfig {
  double rate_hz = 60.0;
  double latency_s = 0.015;
  double noise_sd_m = 1e-4;
  double angle_noise_sd_rad = 0.01 * robot::kPi / 180.0;
  double dropout_probability = 0.03;
  double fit_rms_m = 1e-4;  // what the tracker reports as its marker fit error
  std::vector<OcclusionWindow> occlusions;
  std::vector<TrackerFault> faults;
  std::uint64_t seed = 1;
};

// Relative motion from sim_host/motion's generator: noise-free, no dropouts, no jitter, with
// angles (base A, B, C = 0: the rotation is relative to p_goal), sampled at `rate_hz` over
// [0, duration_s]. Throws std::invalid_argument on a bad configuration.
codegen::Trace synthetic_relative_motion(BreathingConfig breathing, double duration_s,
                                         double rate_hz = 1000.0);

class TargetTrackerSource final : public TrackerSource {
 public:
  struct Sample {
    double t_s;            // tracker time stamp
    robot::Pose truth;     // noise-free target pose in the base frame
    bool lost;             // dropout: never sent
    bool occluded;         // sent flagged invalid
    bool outlier = false;  // an outlier spike was added to the measurement
    bool faulty = false;   // any measurement fault acted (offset, frozen, time shift, outlier)
  };

  // `relative_motion` needs >= 1 row; a trace without angles means no rotation.
  TargetTrackerSource(codegen::Trace relative_motion, const robot::Pose& goal,
                      TrackerMeasurementConfig config);

  // TrackerSource: the measured sample stamped t_s (call with non-decreasing t_s).
  TrackerPose pose(double t_s) override;
  double latency_s() const override { return config_.latency_s; }

  // Noise-free target pose at any time (scoring).
  robot::Pose truth_pose(double t_s) const;
  const std::vector<Sample>& samples() const { return samples_; }
  // The truth of every sample (lost and occluded ones included) as a trace: absolute pose in
  // the base frame, x/y/z in mm and KUKA A, B, C in deg.
  codegen::Trace truth_trace() const;
  void write_truth(const std::string& path) const;

  const TrackerMeasurementConfig& config() const { return config_; }
  const robot::Pose& goal() const { return goal_; }
  double motion_end_s() const { return motion_.t_s.back(); }
  std::uint64_t lost_count() const { return lost_; }
  std::uint64_t occluded_count() const { return occluded_; }
  std::uint64_t queries_beyond_motion() const { return beyond_; }  // held at the last row
  std::uint64_t outlier_count() const { return outliers_; }

 private:
  codegen::Trace motion_;
  robot::Pose goal_;
  TrackerMeasurementConfig config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  std::mt19937_64 fault_rng_;
  std::vector<Sample> samples_;
  std::uint64_t lost_ = 0, occluded_ = 0, beyond_ = 0, outliers_ = 0;
};

}  // namespace needle::sim
