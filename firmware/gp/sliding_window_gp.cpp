#include "firmware/gp/sliding_window_gp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace needle::gp {
namespace {
using ConstMap = Eigen::Map<const Eigen::VectorXd>;
using ArrayMap = Eigen::Map<Eigen::ArrayXd>;  // a view: no allocation
constexpr double kLogTwoPi = 1.83787706640934548356;

double dot(const double* a, const double* b, int n) {
  return n <= 0 ? 0.0 : ConstMap(a, n).dot(ConstMap(b, n));
}
}  // namespace

WindowConfigError SlidingWindowGp::configure(const QuasiPeriodicHyperparameters& h,
                                             int window_samples, double min_spacing_s) {
  configured_ = false;
  reset();
  if (validate(h) != HyperparameterError::kNone) return WindowConfigError::kHyperparameters;
  if (window_samples < 2 || window_samples > kGpWindow) return WindowConfigError::kWindowSize;
  if (!std::isfinite(min_spacing_s) || min_spacing_s < 0.0 || min_spacing_s > 10.0)
    return WindowConfigError::kSpacing;
  kernel_ = QuasiPeriodicKernel(h);
  window_samples_ = window_samples;
  min_spacing_s_ = min_spacing_s;
  configured_ = true;
  return WindowConfigError::kNone;
}

void SlidingWindowGp::reset() {
  factor_.clear();
  ++factor_version_;
  mean_ = 0.0;
  invalidate_knots();
}

void SlidingWindowGp::invalidate_knots() {
  for (KnotRow& row : knots_) row.valid = false;
}

InsertOutcome SlidingWindowGp::insert(double t_s, double y) { return insert(t_s, y, t_s); }

InsertOutcome SlidingWindowGp::insert(double t_s, double y, double stamp_s, OldestBin oldest) {
  InsertOutcome outcome;
  if (!configured_ || !std::isfinite(t_s) || !std::isfinite(y)) return outcome;
  if (factor_.size() > 0 && !(t_s > newest_sample_s_)) return outcome;

  // The sample joins the newest bin if it is within min_spacing_s of the bin's first sample; the
  // entry to append is then the bin's new mean, with noise sn2 / count.
  const bool joins_newest = factor_.size() > 0 && (t_s - newest_first_s_) < min_spacing_s_;
  if (!joins_newest && factor_.size() > window_samples_) {
    // No room for a new bin: drop the oldest first. Only the mean is needed below (u and w are
    // carried through the drop); the solution is refreshed once, at the end.
    drop_oldest_entry();
    refresh_mean();
  }
  const int n = factor_.size();
  const int count = joins_newest ? counts_[n - 1] + 1 : 1;
  double t_entry_s = t_s, y_entry = y, stamp_entry_s = stamp_s;
  if (joins_newest) {
    const double weight = 1.0 / count;
    t_entry_s = times_s_[n - 1] + weight * (t_s - times_s_[n - 1]);
    y_entry = values_[n - 1] + weight * (y - values_[n - 1]);
    stamp_entry_s = stamps_s_[n - 1] + weight * (stamp_s - stamps_s_[n - 1]);
  }
  const double noise_variance = kernel_.noise_variance() / count;
  // The entries that stay: all, or all but the newest bin (which is re-appended merged).
  const int kept = joins_newest ? n - 1 : n;

  // v = L^-1 k(X, t_entry): the new factor row, and the one-step prediction of the entry
  // (L^-1 k of the kept prefix is the prefix of v). A sample that opens a bin at the time a
  // point prediction with variance was just made for (the outlier gate's) has it already: the
  // same arithmetic on the same factor, so the copy is the same to the bit.
  const bool solved = !joins_newest && point_solve_.version == factor_version_ &&
                      point_solve_.t_s == t_entry_s && point_solve_.valid;
  fill_kernel_row(t_entry_s, !solved);
  if (solved) {
    std::copy(v_, v_ + n, row_);
  } else {
    factor_.forward_solve(row_, row_);
  }
  const double prior = kernel_.prior_variance() + noise_variance;
  const double projected = dot(row_, row_, kept);
  const double row_u = dot(row_, u_, kept), row_w = dot(row_, w_, kept);
  if (kept > 0) {
    // Posterior of the kept window: mean m_k, z_k = u - m_k w (O(n), no solve).
    const double kept_mean = joins_newest ? (n * mean_ - values_[n - 1]) / kept : mean_;
    const double predicted = kept_mean + row_u - kept_mean * row_w;
    const double predictive_variance = std::max(prior - projected, noise_variance);
    outcome.residual = y_entry - predicted;
    outcome.innovation = outcome.residual / std::sqrt(predictive_variance);
    outcome.has_innovation = true;
  }

  ++factor_version_;
  if (joins_newest) factor_.pop_newest();
  double diagonal_squared = prior - projected;
  if (diagonal_squared < noise_variance) {
    diagonal_squared = noise_variance;  // exact arithmetic gives >= sn2 / count
    outcome.variance_clamped = true;
  }
  const double diagonal = std::sqrt(diagonal_squared);
  // The new entries of u = L^-1 y and w = L^-1 1 (the row is the new row of L).
  const double u_new = (y_entry - row_u) / diagonal;
  const double w_new = (1.0 - row_w) / diagonal;
  if (!factor_.append_row(row_, diagonal)) {
    // Unreachable with a valid configuration (capacity n_D + 1, diagonal >= sn2 / count > 0):
    // start over rather than keep a factor that no longer matches the stored samples.
    reset();
    return outcome;
  }
  store_entry(kept, t_entry_s, y_entry, stamp_entry_s, u_new, w_new, count);
  if (!joins_newest) newest_first_s_ = t_s;
  newest_sample_s_ = t_s;

  if (oldest == OldestBin::kDropNow && factor_.size() > window_samples_) drop_oldest_entry();
  refresh_solution();
  outcome.inserted = true;
  return outcome;
}

bool SlidingWindowGp::trim() {
  if (factor_.size() <= window_samples_) return false;
  drop_oldest_entry();
  refresh_solution();
  return true;
}

void SlidingWindowGp::fill_kernel_row(double t_entry_s, bool values) {
  // sin/cos of pi (t - t_i) / p from the stored ones of the newest entry by one rotation (no sin()
  // per entry); k = c exp(log_shape) with the exponentials in one vectorised pass.
  const int n = factor_.size();
  const double w = kernel_.half_phase_per_s();
  if (n == 0) return;
  const double delta_s = t_entry_s - times_s_[n - 1];
  const double sd = std::sin(w * delta_s), cd = std::cos(w * delta_s);
  for (int i = 0; i < n; ++i) {
    const double s_new = sin_newest_[i] * cd + cos_newest_[i] * sd;
    cos_next_[i] = cos_newest_[i] * cd - sin_newest_[i] * sd;
    sin_next_[i] = s_new;
    if (values) row_[i] = kernel_.log_shape(t_entry_s - times_s_[i], s_new);
  }
  if (values) ArrayMap(row_, n) = kernel_.prior_variance() * ArrayMap(row_, n).exp();
}

void SlidingWindowGp::store_entry(int index, double t_entry_s, double y_entry, double stamp_entry_s,
                                  double u_new, double w_new, int count) {
  times_s_[index] = t_entry_s;
  values_[index] = y_entry;
  stamps_s_[index] = stamp_entry_s;
  u_[index] = u_new;
  w_[index] = w_new;
  std::copy(sin_next_, sin_next_ + index, sin_newest_);
  std::copy(cos_next_, cos_next_ + index, cos_newest_);
  sin_newest_[index] = 0.0;
  cos_newest_[index] = 1.0;
  counts_[index] = count;
  // The cached knot rows: entries before `index` are unchanged, this one is new.
  for (KnotRow& row : knots_) {
    if (row.valid) fill_knot_entry(row, index);
  }
}

void SlidingWindowGp::drop_oldest_entry() {
  factor_.drop_oldest();
  ++factor_version_;
  factor_.carry_through_drop(u_);
  factor_.carry_through_drop(w_);
  const int m = factor_.size();
  std::copy(times_s_ + 1, times_s_ + 1 + m, times_s_);
  std::copy(values_ + 1, values_ + 1 + m, values_);
  std::copy(stamps_s_ + 1, stamps_s_ + 1 + m, stamps_s_);
  std::copy(counts_ + 1, counts_ + 1 + m, counts_);
  std::copy(sin_newest_ + 1, sin_newest_ + 1 + m, sin_newest_);
  std::copy(cos_newest_ + 1, cos_newest_ + 1 + m, cos_newest_);
  for (KnotRow& row : knots_) {
    if (!row.valid) continue;
    std::copy(row.k + 1, row.k + 1 + m, row.k);
    std::copy(row.dk + 1, row.dk + 1 + m, row.dk);
  }
}

void SlidingWindowGp::refresh_mean() {
  const int n = factor_.size();
  mean_ = n > 0 ? ConstMap(values_, n).mean() : 0.0;
}

void SlidingWindowGp::refresh_solution() {
  const int n = factor_.size();
  refresh_mean();
  // z = L^-1 (y - m 1) = u - m w: O(n), no forward solve.
  for (int i = 0; i < n; ++i) z_[i] = u_[i] - mean_ * w_[i];
  std::copy(z_, z_ + n, alpha_);
  factor_.backward_solve(alpha_);
}

void SlidingWindowGp::predict(double t_first_s, double step_s, int count,
                              std::uint32_t variance_mask, AxisPrediction& out) const {
  const int n = factor_.size();
  const int points = std::clamp(count, 0, kHorizonPoints);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  point_solve_.valid = false;  // k_star_ and v_ are about to change
  out.mean.setConstant(nan);
  out.mean_rate.setConstant(nan);
  out.latent_variance.setConstant(nan);

  const double c = kernel_.prior_variance();
  for (int k = 0; k < points; ++k) {
    fill_prediction_row(t_first_s + k * step_s, k_star_, dk_star_);
    out.mean(k) = mean_ + dot(k_star_, alpha_, n);
    out.mean_rate(k) = dot(dk_star_, alpha_, n);
    if ((variance_mask & variance_at(k)) != 0) {
      factor_.forward_solve(k_star_, v_);
      out.latent_variance(k) = std::max(c - dot(v_, v_, n), 0.0);
      point_solve_ = {points == 1, t_first_s, factor_version_};  // insert() may reuse v_
    }
  }
}

void SlidingWindowGp::fill_knot_entry(KnotRow& row, int i) const {
  const double tau = row.t_s - times_s_[i];
  const double phase = kernel_.half_phase_per_s() * tau;
  const double sin_phase = std::sin(phase), cos_phase = std::cos(phase);
  row.k[i] = kernel_.prior_variance() * std::exp(kernel_.log_shape(tau, sin_phase));
  row.dk[i] = row.k[i] * kernel_.log_shape_rate(tau, sin_phase, cos_phase);
}

void SlidingWindowGp::fill_prediction_row(double t_s, double* k, double* dk) const {
  // sin/cos of pi tau / p from the newest entry's by one rotation (no sin() per entry); the
  // arithmetic and the exp() in separate passes so both vectorise.
  const int n = factor_.size();
  if (n == 0) return;
  const double w = kernel_.half_phase_per_s();
  const double delta_s = t_s - times_s_[n - 1];
  const double sd = std::sin(w * delta_s), cd = std::cos(w * delta_s);
  for (int i = 0; i < n; ++i) {
    const double tau = t_s - times_s_[i];
    const double sin_phase = sin_newest_[i] * cd + cos_newest_[i] * sd;
    const double cos_phase = cos_newest_[i] * cd - sin_newest_[i] * sd;
    k[i] = kernel_.log_shape(tau, sin_phase);
    dk[i] = kernel_.log_shape_rate(tau, sin_phase, cos_phase);
  }
  ArrayMap(k, n) = kernel_.prior_variance() * ArrayMap(k, n).exp();
  ArrayMap(dk, n) *= ArrayMap(k, n);
}

void SlidingWindowGp::predict_at_knot(double t_s, bool cache, double& mean,
                                      double& mean_rate) const {
  const int n = factor_.size();
  const double* k = k_star_;
  const double* dk = dk_star_;
  if (cache) {
    ++knot_clock_;
    KnotRow* row = nullptr;
    for (KnotRow& candidate : knots_) {
      if (candidate.valid && candidate.t_s == t_s) row = &candidate;
    }
    if (row == nullptr) {  // a new knot takes the slot used least recently
      row = &knots_[0];
      for (KnotRow& candidate : knots_) {
        if (!candidate.valid) {
          row = &candidate;
          break;
        }
        if (candidate.last_use < row->last_use) row = &candidate;
      }
      row->valid = true;
      row->t_s = t_s;
      fill_prediction_row(t_s, row->k, row->dk);
    }
    row->last_use = knot_clock_;
    k = row->k;
    dk = row->dk;
  } else {
    point_solve_.valid = false;  // k_star_ changes
    fill_prediction_row(t_s, k_star_, dk_star_);
  }
  mean = mean_ + dot(k, alpha_, n);
  mean_rate = dot(dk, alpha_, n);
}

double SlidingWindowGp::log_marginal_likelihood() const {
  const int n = factor_.size();
  return -0.5 * dot(z_, z_, n) - factor_.half_log_determinant() - 0.5 * n * kLogTwoPi;
}

}  // namespace needle::gp
