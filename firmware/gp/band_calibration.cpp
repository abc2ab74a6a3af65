#include "firmware/gp/band_calibration.hpp"

#include <algorithm>
#include <cmath>

namespace needle::gp {

bool BandCalibration::valid(const BandCalibrationConfig& config) {
  return std::isfinite(config.memory_s) && config.memory_s > 0.0 &&
         std::isfinite(config.min_scale) && config.min_scale > 0.0 &&
         std::isfinite(config.max_scale) && config.max_scale >= config.min_scale &&
         std::isfinite(config.min_weight) && config.min_weight >= 0.0 &&
         std::isfinite(config.max_gap_s) && config.max_gap_s > 0.0;
}

bool BandCalibration::configure(const BandCalibrationConfig& config) {
  if (!valid(config)) return false;
  config_ = config;
  reset();
  return true;
}

void BandCalibration::reset() {
  count_ = 0;
  have_previous_ = false;
  z2_sum_.setZero();
  weight_ = 0.0;
  last_scored_t_s_ = 0.0;
  scored_ = 0;
}

void BandCalibration::record(double target_t_s, const Coordinates& mean,
                             const Coordinates& variance) {
  if (!std::isfinite(target_t_s) || !mean.allFinite() || !variance.allFinite() ||
      !(variance.minCoeff() > 0.0))
    return;
  if (have_previous_ && !(target_t_s > previous_t_s_)) return;  // could never be scored
  if (count_ == kPending) {
    // Full: the prediction with the earliest target gives way.
    int earliest = 0;
    for (int i = 1; i < count_; ++i)
      if (pending_[i].target_t_s < pending_[earliest].target_t_s) earliest = i;
    pending_[earliest] = pending_[--count_];
  }
  pending_[count_++] = Pending{target_t_s, mean, variance};
}

void BandCalibration::observe(double t_s, const Coordinates& value) {
  if (!std::isfinite(t_s) || !value.allFinite()) return;
  if (have_previous_ && !(t_s > previous_t_s_)) return;
  int i = 0;
  while (i < count_) {
    const Pending& p = pending_[i];
    if (p.target_t_s > t_s) {
      ++i;
      continue;
    }
    // Its target time lies in (previous, t_s]: the measurement there is on the line between the
    // two samples, unless they are a gap apart (then the prediction is not scored).
    if (have_previous_ && t_s - previous_t_s_ <= config_.max_gap_s) {
      const double w = (p.target_t_s - previous_t_s_) / (t_s - previous_t_s_);
      score(p, p.target_t_s, previous_value_ + w * (value - previous_value_));
    }
    pending_[i] = pending_[--count_];
  }
  have_previous_ = true;
  previous_t_s_ = t_s;
  previous_value_ = value;
}

void BandCalibration::score(const Pending& p, double t_s, const Coordinates& value) {
  if (scored_ > 0 && t_s > last_scored_t_s_) {
    const double decay = std::exp(-(t_s - last_scored_t_s_) / config_.memory_s);
    z2_sum_ *= decay;
    weight_ *= decay;
  }
  if (scored_ == 0 || t_s > last_scored_t_s_) last_scored_t_s_ = t_s;
  z2_sum_ += ((value - p.mean).array().square() / p.variance.array()).matrix();
  weight_ += 1.0;
  ++scored_;
}

Coordinates BandCalibration::variance_scale() const {
  if (weight_ < config_.min_weight || weight_ <= 0.0) return Coordinates::Ones();
  return (z2_sum_ / weight_).cwiseMax(config_.min_scale).cwiseMin(config_.max_scale);
}

}  // namespace needle::gp
