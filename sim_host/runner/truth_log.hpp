#pragma once
// The simulator's truth of the target, written by lbr_sim for a scorer in another process:
//   target_truth.csv : the noise-free target pose on a 1 ms grid (t_s, x_m, y_m, z_m, qw, qx, qy,
//                      qz), node time, from 0 to the end of the run plus the prediction horizon;
//   truth_meta.json  : the registered goal pose (position, quaternion), the scenario and seed.
// TruthLog reads both back as a TargetTruth (linear interpolation; the target moves < 0.1 mm
// per ms, so the interpolation error is far below a micrometre).
#include <string>
#include <vector>

#include "sim_host/runner/run_recorder.hpp"
#include "sim_host/sim/target_tracker_source.hpp"

namespace needle::runner {

inline constexpr double kTruthLogStep_s = 0.001;

// Throws std::runtime_error if the files cannot be written.
void write_truth_log(const std::string& dir, const sim::TargetTrackerSource& source, double end_s,
                     const std::string& scenario, std::uint64_t seed);

class TruthLog final : public TargetTruth {
 public:
  // Throws std::runtime_error naming the file on anything malformed.
  explicit TruthLog(const std::string& dir);
  robot::Pose truth_pose(double t_s) const override;
  const robot::Pose& goal() const override { return goal_; }
  double end_s() const { return t0_s_ + kTruthLogStep_s * static_cast<double>(rows_.size() - 1); }

 private:
  struct Row {
    Eigen::Vector3d p;
    Eigen::Vector4d q;  // w, x, y, z
  };
  std::vector<Row> rows_;
  double t0_s_ = 0.0;
  robot::Pose goal_;
};

// The node time of every SYNC, from lbr_sim's joints.csv (one row per plant advance = per SYNC).
std::vector<double> read_sync_times(const std::string& joints_csv);

}  // namespace needle::runner
