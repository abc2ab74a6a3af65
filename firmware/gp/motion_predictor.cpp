#include "firmware/gp/motion_predictor.hpp"

#include <cmath>
#include <limits>

namespace needle::gp {

PredictorConfigResult MotionPredictor::configure(const MotionPredictorConfig& config) {
  configured_ = false;
  PredictorConfigResult result;
  for (int i = 0; i < kGpOutputs; ++i) {
    const HyperparameterError error = validate(config.axes[static_cast<std::size_t>(i)]);
    if (error != HyperparameterError::kNone) {
      result.error = PredictorConfigError::kAxisHyperparameters;
      result.axis = i;
      result.hyperparameter_error = error;
      return result;
    }
  }
  if (config.window_samples < 2 || config.window_samples > kGpWindow) {
    result.error = PredictorConfigError::kWindowSize;
    return result;
  }
  if (!std::isfinite(config.min_spacing_s) || config.min_spacing_s < 0.0 ||
      config.min_spacing_s > 10.0) {
    result.error = PredictorConfigError::kSpacing;
    return result;
  }
  if (!config.goal.position_mm.allFinite() || !config.goal.abc_deg.allFinite()) {
    result.error = PredictorConfigError::kGoal;
    return result;
  }
  if (!(config.max_offset_mm > 0.0) || !std::isfinite(config.max_offset_mm) ||
      !(config.max_rotation_deg > 0.0) || !(config.max_rotation_deg <= 90.0)) {
    result.error = PredictorConfigError::kLimits;
    return result;
  }
  if (validate(config.phase_clock) != PhaseClockConfigError::kNone) {
    result.error = PredictorConfigError::kPhaseClock;
    return result;
  }
  if (!valid(config.autoregression) || !valid(config.stack)) {
    result.error = PredictorConfigError::kAutoregression;
    return result;
  }
  clock_.configure(config.phase_clock);
  ar_.configure(config.autoregression);
  stack_.configure(config.stack);
  for (int i = 0; i < kGpOutputs; ++i) {
    axes_[static_cast<std::size_t>(i)].configure(config.axes[static_cast<std::size_t>(i)],
                                                 config.window_samples, config.min_spacing_s);
  }
  config_ = config;
  configured_ = true;
  reset();
  return result;
}

void MotionPredictor::reset() {
  for (SlidingWindowGp& gp : axes_) gp.reset();
  clock_.reset();
  ar_.reset();
  stack_.reset();
  refit_pending_ = false;
  steps_since_new_bin_ = 0;
  newest_t_s_ = -1e300;
  innovation_.setZero();
  has_innovation_ = false;
  counters_ = PredictorCounters{};
}

SampleVerdict MotionPredictor::reject(SampleVerdict verdict) {
  ++counters_.rejected;
  return verdict;
}

SampleVerdict MotionPredictor::add_sample(const TrackerSample& sample) {
  if (!configured_) return reject(SampleVerdict::kNotConfigured);
  if (!sample.valid) return reject(SampleVerdict::kFlaggedInvalid);
  if (!std::isfinite(sample.t_s) || !sample.position_mm.allFinite() ||
      !sample.abc_deg.allFinite()) {
    return reject(SampleVerdict::kNotFinite);
  }
  TrackedPose pose;
  pose.position_mm = sample.position_mm;
  pose.abc_deg = sample.abc_deg;
  return add_coordinates(sample.t_s, relative_coordinates(config_.goal, pose));
}

int MotionPredictor::pending_drops() const {
  int count = 0;
  for (const SlidingWindowGp& axis : axes_) count += axis.size() > config_.window_samples ? 1 : 0;
  return count;
}

bool MotionPredictor::deferred_step(bool cycle_inserted_samples) {
  // Calls (one per Ts) before the next bin can open, this one included.
  const double bin_calls = config_.min_spacing_s / (clock_.rate() * kSamplePeriod_s);
  const int calls_left = static_cast<int>(std::floor(bin_calls + 1e-9)) - steps_since_new_bin_;
  if (steps_since_new_bin_ < 1000000) ++steps_since_new_bin_;
  const int jobs = pending_drops() + (refit_pending_ ? 1 : 0);
  if (cycle_inserted_samples && jobs < calls_left) return false;  // a quieter cycle will do
  return run_job();
}

bool MotionPredictor::run_job() {
  for (SlidingWindowGp& axis : axes_) {
    if (axis.trim()) return true;
  }
  if (!refit_pending_) return false;
  ar_.refit();
  refit_pending_ = false;
  return true;
}

void MotionPredictor::after_insert() {
  const WindowHistory history(axes_);
  if (!config_.autoregression.enabled || !history.newest_bin_opened()) return;
  refit_pending_ = ar_.add_rows(history) || refit_pending_;
  stack_.score(history);
  // The prediction 150 ms ahead of the sample that opened the bin, recorded now (O(n), from the
  // horizon's kept knots), so its lead does not depend on when the jobs run: from the windows
  // and the fit as they stand, the oldest bins not yet dropped and the refit not yet done, in
  // both modes alike.
  record_stack_prediction();
}

void MotionPredictor::record_stack_prediction() {
  const WindowHistory history(axes_);
  // Scored only once the windows are full: a filling window's GP is not the one that will run.
  if (!ready()) return;
  const double lead_s = config_.stack.horizon_s;
  const double t_target_s = history.stamp_s(0) + lead_s;
  CandidatePredictions predicted;
  predicted.setConstant(std::nan(""));
  const double s = clock_.phase_time(t_target_s);
  for (int i = 0; i < kGpOutputs; ++i) predicted(i, 0) = gp_mean(i, s);
  ar_.knot_offsets(history, knots_);
  double rate = 0.0;
  for (int i = 0; i < kGpOutputs; ++i) {
    if (knots_.axis_valid)
      predicted(i, 1) = history.value(i, 0) + offset_at(knots_.axis, i, lead_s, rate);
    if (knots_.cross_valid && i < kCrossAxes)
      predicted(i, 2) = history.value(i, 0) + offset_at(knots_.cross, i, lead_s, rate);
  }
  stack_.record(t_target_s, predicted);
}

double MotionPredictor::gp_mean(int axis, double s) const {
  const SlidingWindowGp& gp = axes_[static_cast<std::size_t>(axis)];
  if (config_.interpolate_horizon) {
    HorizonKnots knots = knot_interval(s);
    for (int j = 0; j < knots.count; ++j)
      gp.predict_at_knot(knots.time_s(j), true, knots.mean[j], knots.rate[j]);
    double mean = 0.0, rate = 0.0;
    interpolate_knots(knots, s, mean, rate);
    return mean;
  }
  gp.predict(s, kSamplePeriod_s, 1, 0u, axis_point_);
  return axis_point_.mean(0);
}

SampleVerdict MotionPredictor::add_coordinates(double t_s, const Coordinates& coordinates) {
  if (!configured_) return reject(SampleVerdict::kNotConfigured);
  if (!std::isfinite(t_s) || !coordinates.allFinite()) return reject(SampleVerdict::kNotFinite);
  if (coordinates.head<3>().norm() > config_.max_offset_mm ||
      coordinates.tail<3>().norm() > config_.max_rotation_deg) {
    return reject(SampleVerdict::kOutOfRange);
  }
  if (window_size() > 0 && !(t_s > newest_sample_time_s()))
    return reject(SampleVerdict::kNotIncreasing);

  // All axes share time stamps and policy, so they accept and drop the same samples. The oldest
  // bin stays until the jobs run (below, or deferred_step()), so both modes do the same work.
  const OldestBin oldest = OldestBin::kKeepUntilTrim;
  const double s = clock_.observe(t_s, coordinates(config_.phase_clock.reference_axis));
  newest_t_s_ = t_s;
  bool innovation_available = true;
  for (int i = 0; i < kGpOutputs; ++i) {
    const InsertOutcome outcome =
        axes_[static_cast<std::size_t>(i)].insert(s, coordinates(i), t_s, oldest);
    innovation_(i) = outcome.innovation;
    innovation_available = innovation_available && outcome.has_innovation;
    if (outcome.variance_clamped) ++counters_.variance_clamps;
  }
  has_innovation_ = innovation_available;
  ++counters_.accepted;
  if (WindowHistory(axes_).newest_bin_opened()) steps_since_new_bin_ = 0;
  after_insert();
  if (!config_.deferred_work) {
    for (int job = 0; job <= kGpOutputs && run_job(); ++job) {  // six drops and the refit at most
    }
  }
  return SampleVerdict::kAccepted;
}

void MotionPredictor::predict_horizon(double t_first_s, HorizonPrediction& out,
                                      std::uint32_t variance_mask) const {
  out.t_first_s = t_first_s;
  out.step_s = kSamplePeriod_s;
  // The GPs run in phase time: points ds = rate Ts apart, rates scaled back by ds/dt.
  const double s_first = clock_.phase_time(t_first_s);
  const double rate = clock_.rate();
  const double step = kSamplePeriod_s * rate;
  HorizonKnots knots = knots_covering(s_first, s_first + kHorizonSteps * step);
  const bool interpolate = config_.interpolate_horizon && knots.count > 0;
  for (int i = 0; i < kGpOutputs; ++i) {
    const SlidingWindowGp& gp = axes_[static_cast<std::size_t>(i)];
    if (interpolate) {
      for (int j = 0; j < knots.count; ++j) {
        gp.predict_at_knot(knots.time_s(j), j < SlidingWindowGp::kCachedKnots, knots.mean[j],
                           knots.rate[j]);
      }
      axis_prediction_.latent_variance.setConstant(std::numeric_limits<double>::quiet_NaN());
      for (int k = 0; k < kHorizonPoints; ++k) {
        interpolate_knots(knots, s_first + k * step, axis_prediction_.mean(k),
                          axis_prediction_.mean_rate(k));
        // A variance is one exact evaluation at its point.
        if ((variance_mask & variance_at(k)) == 0) continue;
        gp.predict(s_first + k * step, step, 1, variance_at(0), axis_point_);
        axis_prediction_.latent_variance(k) = axis_point_.latent_variance(0);
      }
    } else {
      gp.predict(s_first, step, kHorizonPoints, variance_mask, axis_prediction_);
    }
    out.mean.row(i) = axis_prediction_.mean.transpose();
    out.mean_rate.row(i) = axis_prediction_.mean_rate.transpose() * rate;
    out.latent_variance.row(i) = axis_prediction_.latent_variance.transpose();
  }
  if (config_.autoregression.enabled) stack_horizon(out);
}

void MotionPredictor::stack_horizon(HorizonPrediction& out) const {
  const StackWeights& w = stack_.weights();
  if ((w.col(0).array() == 1.0).all()) return;  // the GPs alone
  const WindowHistory history(axes_);
  if (history.size() < 2) return;
  ar_.knot_offsets(history, knots_);
  if (!knots_.axis_valid) return;
  const double s_n = history.stamp_s(0);
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double h_s = out.t_first_s + k * out.step_s - s_n;
    const double ramp_s = config_.stack.ramp_s;
    const double ramp = ramp_s > 0.0 && h_s < ramp_s ? h_s / ramp_s : 1.0;
    for (int i = 0; i < kGpOutputs; ++i) {
      double ar_rate = 0.0, cross_rate = 0.0;
      const double ar = offset_at(knots_.axis, i, h_s, ar_rate);
      const bool cross = i < kCrossAxes && knots_.cross_valid;
      const double xyz = cross ? offset_at(knots_.cross, i, h_s, cross_rate) : 0.0;
      if (!std::isfinite(ar) || !std::isfinite(xyz)) continue;  // beyond the knots: GP alone
      const double y_n = history.value(i, 0);
      const double w_ar = ramp * w(i, 1), w_xyz = cross ? ramp * w(i, 2) : 0.0;
      const double w_gp = 1.0 - w_ar - w_xyz;
      out.mean(i, k) = w_gp * out.mean(i, k) + w_ar * (y_n + ar) + w_xyz * (y_n + xyz);
      out.mean_rate(i, k) = w_gp * out.mean_rate(i, k) + w_ar * ar_rate + w_xyz * cross_rate;
    }
  }
}

Coordinates MotionPredictor::window_log_likelihood() const {
  Coordinates out;
  for (int i = 0; i < kGpOutputs; ++i)
    out(i) = axes_[static_cast<std::size_t>(i)].log_marginal_likelihood();
  return out;
}

double MotionPredictor::newest_sample_time_s() const {
  return window_size() > 0 ? newest_t_s_ : -1e300;
}

}  // namespace needle::gp
