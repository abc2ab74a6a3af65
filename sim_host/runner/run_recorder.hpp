#pragma once
// Scores and logs a run cycle by cycle: run.csv (the columns sim_host/runner/plot_run.py reads)
// and the figures of summary.json. Errors are scored from the first cycle of the
// insertion to the end of the run; the truth is the simulator's noise-free target pose composed
// with the planned path (the path sample the reference was made from).
#include <cstdint>
#include <deque>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "firmware/clik/clik_types.hpp"
#include "firmware/control/telemetry.hpp"
#include "sim_host/sim/target_tracker_source.hpp"

namespace needle::runner {

// The target's noise-free pose (simulation truth): the simulator's tracker source in-process,
// or the truth log lbr_sim writes (sim_host/runner/truth_log.hpp) when scoring two processes.
class TargetTruth {
 public:
  virtual ~TargetTruth() = default;
  virtual robot::Pose truth_pose(double t_s) const = 0;
  virtual const robot::Pose& goal() const = 0;
};

class SourceTruth final : public TargetTruth {
 public:
  explicit SourceTruth(const sim::TargetTrackerSource& source) : source_(source) {}
  robot::Pose truth_pose(double t_s) const override { return source_.truth_pose(t_s); }
  const robot::Pose& goal() const override { return source_.goal(); }

 private:
  const sim::TargetTrackerSource& source_;
};

struct CycleTiming {
  double compute_us = 0.0;   // step() only
  double lateness_us = 0.0;  // wake-up after the cycle's deadline (real time; 0 in lockstep)
  bool deadline_miss = false;
};

class RunRecorder {
 public:
  // Opens out_dir/run.csv. `path` and `truth` must outlive the recorder.
  RunRecorder(const std::string& out_dir, const std::vector<clik::PathSample>& path,
              const Eigen::Vector3d& goal_position_m, const TargetTruth& truth);

  // truth_t_s: the simulator's time of this cycle's measurement (tracker clock).
  void record(const control::Telemetry& telemetry, double truth_t_s, const CycleTiming& timing);

  // Summary (the acceptance keys plus extras). `extra` is merged in.
  nlohmann::json summary(const nlohmann::json& extra) const;
  std::uint64_t cycles() const { return cycles_; }
  // Stops writing run.csv rows (long soaks: ~0.7 kB per cycle); the summary is unaffected.
  void disable_csv() { csv_enabled_ = false; }
  bool insertion_started() const { return scoring_; }

 private:
  struct Stat {
    double sum_sq = 0.0, max = 0.0;
    std::uint64_t n = 0;
    void add(double v) {
      sum_sq += v * v;
      if (v > max) max = v;
      ++n;
    }
    nlohmann::json json() const;
  };
  struct PendingPrediction {
    double target_t_s;
    Eigen::Vector3d mean_mm, std_mm;  // std: the displayed (calibrated) band's sd
  };

  std::ofstream csv_;
  const std::vector<clik::PathSample>& path_;
  Eigen::Vector3d goal_position_m_;
  const TargetTruth& truth_;
  std::deque<PendingPrediction> pending_;
  bool scoring_ = false;
  bool csv_enabled_ = true;
  std::uint64_t cycles_ = 0, deadline_misses_ = 0, constraint_violations_ = 0, torque_clips_ = 0;
  int mpc_iterations_max_ = 0;
  Stat ref_mm_, ref_deg_, truth_mm_, truth_deg_, gp_mm_;
  std::uint64_t band_inside_ = 0, band_checked_ = 0;  // axis errors inside +-2 band sd
  std::vector<double> compute_us_;
  double max_lateness_us_ = 0.0;
  control::Mode final_mode_ = control::Mode::kStartup;
  control::Reason final_reason_ = control::Reason::kNone;
  double final_goal_distance_mm_ = -1.0;
  // Tip vs the moving goal over the last second of the final hold (one instant alone is a
  // draw of the GP's noise-level error; the hold is judged over a second of it).
  static constexpr std::size_t kFinalHoldCycles = 200;
  std::deque<double> final_hold_mm_;
  double scoring_start_s_ = 0.0;
};

}  // namespace needle::runner
