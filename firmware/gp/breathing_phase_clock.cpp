#include "firmware/gp/breathing_phase_clock.hpp"

#include <cmath>

namespace needle::gp {
namespace {

constexpr double kMinIntervalRatio = 0.75;  // accepted crossing interval / current estimate
constexpr double kMaxIntervalRatio = 1.33;
constexpr double kMinPeriodRatio = 0.5;  // estimate / p_ref, hard bounds
constexpr double kMaxPeriodRatio = 2.0;
// A gap longer than this fraction of the period breaks the crossing bookkeeping: a crossing
// interpolated across it would be guesswork.
constexpr double kMaxGapFraction = 0.25;

}  // namespace

PhaseClockConfigError validate(const PhaseClockConfig& c) {
  if (!std::isfinite(c.reference_period_s) || c.reference_period_s < 0.0 ||
      (c.reference_period_s > 0.0 && (c.reference_period_s < 0.5 || c.reference_period_s > 60.0))) {
    return PhaseClockConfigError::kPeriod;
  }
  if (c.reference_axis < 0 || c.reference_axis > 5) return PhaseClockConfigError::kAxis;
  if (!std::isfinite(c.mean_time_constant_s) || c.mean_time_constant_s < 0.0 ||
      c.mean_time_constant_s > 600.0) {
    return PhaseClockConfigError::kTimeConstant;
  }
  if (!std::isfinite(c.prefilter_time_constant_s) || c.prefilter_time_constant_s < 0.0 ||
      c.prefilter_time_constant_s > 1.0 || !std::isfinite(c.estimate_gain) ||
      !(c.estimate_gain > 0.0) || c.estimate_gain > 1.0) {
    return PhaseClockConfigError::kTimeConstant;
  }
  if (!std::isfinite(c.hysteresis_fraction) || c.hysteresis_fraction < 0.0 ||
      c.hysteresis_fraction > 1.0 || !std::isfinite(c.min_hysteresis) || c.min_hysteresis < 0.0) {
    return PhaseClockConfigError::kHysteresis;
  }
  return PhaseClockConfigError::kNone;
}

void BreathingPhaseClock::configure(const PhaseClockConfig& config) {
  config_ = config;
  if (enabled() && config_.mean_time_constant_s <= 0.0)
    config_.mean_time_constant_s = 2.0 * config_.reference_period_s;
  reset();
}

void BreathingPhaseClock::reset() {
  started_ = false;
  t_last_s_ = s_last_ = value_last_ = mean_ = variance_ = 0.0;
  period_s_ = config_.reference_period_s;
  rate_ = 1.0;
  armed_up_ = armed_down_ = have_up_ = have_down_ = pending_up_ = pending_down_ = false;
  last_up_s_ = last_down_s_ = pending_up_s_ = pending_down_s_ = 0.0;
  accepted_ = ignored_ = 0;
  samples_ = 0;
}

double BreathingPhaseClock::phase_time(double t_s) const {
  if (!enabled()) return t_s;
  if (!started_) return t_s;
  return s_last_ + (t_s - t_last_s_) * rate_;
}

double BreathingPhaseClock::observe(double t_s, double reference_value) {
  if (!enabled()) return t_s;
  if (!started_) {
    started_ = true;
    t_last_s_ = s_last_ = t_s;  // phase time starts at wall time
    mean_ = filtered_ = reference_value;
    value_last_ = 0.0;
    samples_ = 1;
    return s_last_;
  }
  const double dt_s = t_s - t_last_s_;
  const double s = s_last_ + dt_s * rate_;

  // Running mean and variance (exponentially weighted, irregular sampling); until the weights
  // have built up, the plain average of all samples so far (no start-up bias towards sample 1).
  ++samples_;
  const double alpha = std::fmax(1.0 - std::exp(-dt_s / config_.mean_time_constant_s),
                                 1.0 / static_cast<double>(samples_));
  const double deviation_from_old_mean = reference_value - mean_;
  mean_ += alpha * deviation_from_old_mean;
  variance_ =
      (1.0 - alpha) * (variance_ + alpha * deviation_from_old_mean * deviation_from_old_mean);
  const double beta = config_.prefilter_time_constant_s > 0.0
                          ? 1.0 - std::exp(-dt_s / config_.prefilter_time_constant_s)
                          : 1.0;
  filtered_ += beta * (reference_value - filtered_);
  const double value = filtered_ - mean_;

  if (dt_s > kMaxGapFraction * period_s_) {
    // Too long a gap: start the crossing bookkeeping afresh.
    armed_up_ = armed_down_ = have_up_ = have_down_ = pending_up_ = pending_down_ = false;
  } else {
    const double threshold =
        std::fmax(config_.hysteresis_fraction * std::sqrt(variance_), config_.min_hysteresis);
    // Mean crossings inside a swing (the last one counts: noise may cross back and forth).
    if (value_last_ < 0.0 && value >= 0.0 && armed_up_) {
      pending_up_ = true;
      pending_up_s_ = t_last_s_ + dt_s * (-value_last_) / (value - value_last_);
    } else if (value_last_ > 0.0 && value <= 0.0 && armed_down_) {
      pending_down_ = true;
      pending_down_s_ = t_last_s_ + dt_s * value_last_ / (value_last_ - value);
    }
    if (value > threshold) {
      if (armed_up_ && pending_up_) on_crossing(pending_up_s_, true);  // swing -h -> +h complete
      armed_up_ = pending_up_ = false;
      armed_down_ = true;
    } else if (value < -threshold) {
      if (armed_down_ && pending_down_) on_crossing(pending_down_s_, false);
      armed_down_ = pending_down_ = false;
      armed_up_ = true;
    }
  }
  value_last_ = value;
  t_last_s_ = t_s;
  s_last_ = s;
  return s;
}

void BreathingPhaseClock::on_crossing(double t_cross_s, bool upward) {
  bool& have = upward ? have_up_ : have_down_;
  double& last = upward ? last_up_s_ : last_down_s_;
  if (have) {
    const double interval_s = t_cross_s - last;
    if (interval_s > kMinIntervalRatio * period_s_ && interval_s < kMaxIntervalRatio * period_s_ &&
        interval_s > kMinPeriodRatio * config_.reference_period_s &&
        interval_s < kMaxPeriodRatio * config_.reference_period_s) {
      period_s_ += config_.estimate_gain * (interval_s - period_s_);
      rate_ = config_.reference_period_s / period_s_;
      ++accepted_;
    } else {
      ++ignored_;
    }
  }
  have = true;
  last = t_cross_s;
}

}  // namespace needle::gp
