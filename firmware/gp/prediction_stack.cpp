#include "firmware/gp/prediction_stack.hpp"

#include <Eigen/Cholesky>
#include <cmath>

namespace needle::gp {
namespace {

StackWeights gp_only() {
  StackWeights w = StackWeights::Zero();
  w.col(0).setOnes();
  return w;
}

}  // namespace

bool valid(const StackConfig& c) {
  return c.horizon_s > 0.0 && c.horizon_s <= 10.0 && c.memory_s >= 1.0 && c.memory_s <= 3600.0 &&
         c.ramp_s >= 0.0 && c.ramp_s <= 1.0;
}

void PredictionStack::configure(const StackConfig& config) {
  config_ = config;
  reset();
}

void PredictionStack::reset() {
  first_ = 0;
  count_ = 0;
  last_scored_s_ = -1e300;
  for (auto& m : moments_) m.setZero();
  scored_.fill(0);
  dropped_ = 0;
  weights_ = gp_only();
}

void PredictionStack::record(double t_target_s, const CandidatePredictions& predicted) {
  if (count_ == kMaxPendingRecords) {
    first_ = (first_ + 1) % kMaxPendingRecords;
    --count_;
    ++dropped_;
  }
  Record& r = pending_[(first_ + count_) % kMaxPendingRecords];
  r.t_target_s = t_target_s;
  r.predicted = predicted;
  ++count_;
}

void PredictionStack::score(const WindowHistory& history) {
  while (count_ > 0) {
    const Record& r = pending_[first_];
    int hint = 1;
    Coordinates y;
    if (history.size() < 2 || r.t_target_s > history.stamp_s(1)) return;  // not yet known
    if (history.at(r.t_target_s, 1, kGpOutputs, hint, y)) {
      const double decay = last_scored_s_ > -1e299
                               ? std::exp(-(r.t_target_s - last_scored_s_) / config_.memory_s)
                               : 1.0;
      last_scored_s_ = r.t_target_s;
      for (int i = 0; i < kGpOutputs; ++i)
        update_axis(i, (r.predicted.row(i).array() - y(i)).matrix().transpose(), decay);
    }
    first_ = (first_ + 1) % kMaxPendingRecords;
    --count_;
  }
}

void PredictionStack::update_axis(int axis, const Eigen::Matrix<double, kStackCandidates, 1>& e,
                                  double decay) {
  using Vector = Eigen::Matrix<double, kStackCandidates, 1>;
  using Square = Eigen::Matrix<double, kStackCandidates, kStackCandidates>;
  const auto a = static_cast<std::size_t>(axis);
  // x, y, z have three candidates, the rotations two ("ar_xyz" predicts positions only); a record
  // made before every candidate was ready is not scored.
  const int m = axis < kCrossAxes ? 3 : 2;
  if (!e.head(m).allFinite()) return;
  Vector error = Vector::Zero();
  error.head(m) = e.head(m);
  moments_[a] = decay * moments_[a] + error * error.transpose();
  ++scored_[a];
  weights_.row(axis) = gp_only().row(axis);
  if (scored_[a] < static_cast<std::uint32_t>(kMinScoredRecords)) return;
  Square moments = Square::Identity();  // unused candidates decoupled
  moments.topLeftCorner(m, m) = moments_[a].topLeftCorner(m, m);
  // A tiny ridge keeps A positive definite when two candidates agree exactly.
  moments.diagonal().head(m).array() += 1e-9 * moments.diagonal().head(m).sum() / m;
  const Eigen::LLT<Square> llt(moments);
  if (llt.info() != Eigen::Success) return;
  Vector ones = Vector::Zero();
  ones.head(m).setOnes();
  const Vector w = llt.solve(ones).cwiseMax(0.0);
  const double sum = w.sum();
  if (!(sum > 0.0) || !w.allFinite()) return;
  weights_.row(axis) = (w / sum).transpose();
}

}  // namespace needle::gp
