#pragma once
// Weights that combine the candidate predictors of each axis (the GP, "ar" and, for x, y, z,
// "ar_xyz": lagged_autoregression.hpp) by constrained least squares on their own recent errors:
// per axis, A = sum_r d_r e_r e_r^T over the scored predictions (errors of every candidate at
// once, d_r exponential forgetting), w = A^-1 1 / (1^T A^-1 1) minimises the stacked error
// w^T A w subject to sum w = 1; negative weights are clipped and the rest renormalised.
// record() keeps a prediction made now for a target time `horizon_s` ahead; score() compares the
// records whose target time the complete bins have reached. Until an axis has
// kMinScoredRecords scored records it runs on the GP alone.
#include <Eigen/Core>
#include <cstdint>

#include "firmware/gp/lagged_autoregression.hpp"
#include "firmware/gp/window_history.hpp"

namespace needle::gp {

inline constexpr int kStackCandidates = 3;  // column 0 the GP, 1 "ar", 2 "ar_xyz"
inline constexpr int kMinScoredRecords = 20;
inline constexpr int kMaxPendingRecords = 16;

using CandidatePredictions = Eigen::Matrix<double, kGpOutputs, kStackCandidates>;  // NaN: absent
using StackWeights = Eigen::Matrix<double, kGpOutputs, kStackCandidates>;

struct StackConfig {
  double horizon_s = 0.15;  // the lead the weights are chosen for (the user's horizon)
  double memory_s = 40.0;   // forgetting time constant of the error statistics
  // The autoregressions' weights grow from 0 at lead 0 to their fitted value at ramp_s: at short
  // leads an autoregression repeats the newest sample with its noise, where the GP smooths it
  // (closed loop, firmware/gp/README.md: the tip's largest error 0.171 -> 0.143 mm). 0: no ramp.
  double ramp_s = 0.1;
};

bool valid(const StackConfig& config);

class PredictionStack {
 public:
  void configure(const StackConfig& config);  // config must be valid()
  void reset();
  const StackConfig& config() const { return config_; }

  // A prediction made now for t_target_s; the oldest pending one is dropped when the queue is full.
  void record(double t_target_s, const CandidatePredictions& predicted);
  // Scores the pending records whose target lies in the complete bins; updates the weights.
  void score(const WindowHistory& history);

  const StackWeights& weights() const { return weights_; }
  std::uint32_t scored(int axis) const { return scored_[static_cast<std::size_t>(axis)]; }
  std::uint32_t dropped_records() const { return dropped_; }

 private:
  struct Record {
    double t_target_s = 0.0;
    CandidatePredictions predicted;
  };
  void update_axis(int axis, const Eigen::Matrix<double, kStackCandidates, 1>& error, double decay);

  StackConfig config_;
  Record pending_[kMaxPendingRecords];
  int first_ = 0;  // ring buffer of pending records, oldest first
  int count_ = 0;
  double last_scored_s_ = -1e300;
  std::array<Eigen::Matrix<double, kStackCandidates, kStackCandidates>, kGpOutputs> moments_;
  std::array<std::uint32_t, kGpOutputs> scored_{};
  std::uint32_t dropped_ = 0;
  StackWeights weights_;
};

}  // namespace needle::gp
