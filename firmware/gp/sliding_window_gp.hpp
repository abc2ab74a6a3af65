#pragma once
// One GP axis over a sliding window of tracker samples, with frozen hyperparameters.
//
// Window policy: samples are taken at their true time stamps. Each window entry is a bin: the
// tracker samples that arrive within `min_spacing_s` of the bin's first sample are averaged into
// it (time, value and stamp), and its noise variance is sn2 / count, which is exactly the
// likelihood of the samples it holds when they are close in time (the bin mean is the signal at
// the mean time to ~2 um for three samples of a 10 mm breath, 25 mm/s^2 peak curvature). So n_D
// bins span n_D min_spacing_s or more (breaths), no measurement is thrown away (at 60 Hz and
// 50 ms, three per bin: a bin's noise sd is 1/sqrt(3) of a sample's), and the newest bin always
// holds the freshest measurement. Updating the newest bin pops its row of the factor (free) and
// appends the merged one.
//
// Per insert, O(n^2): kernel row, one forward substitution (it gives the new factor row and the
// innovation at once), pop of the newest bin when the sample joins it, append, drop of the oldest
// bin when the window is over n_D (rank-1 update), then z = L^-1 (y - m) = u - m w from the
// vectors u = L^-1 y, w = L^-1 1 carried along in O(n), and alpha = L^-T z.
// Mean: constant window mean m (as the oracles), subtracted before regression, added back.
//
// The object is large (~210 kB): allocate it statically, never on a thread stack.
#include <Eigen/Core>
#include <cstdint>

#include "firmware/common/dimensions.hpp"
#include "firmware/gp/quasi_periodic_kernel.hpp"
#include "firmware/gp/sliding_cholesky.hpp"

namespace needle::gp {

// Posterior at up to kHorizonPoints equally spaced times.
struct AxisPrediction {
  Eigen::Matrix<double, kHorizonPoints, 1> mean;       // unit
  Eigen::Matrix<double, kHorizonPoints, 1> mean_rate;  // d mean / dt, unit/s (analytic)
  Eigen::Matrix<double, kHorizonPoints, 1>
      latent_variance;  // unit^2, noise excluded; NaN where not requested
};

// Bit k of a variance mask asks for the latent variance at point k (each costs one O(n^2) solve).
inline constexpr std::uint32_t variance_at(int point) { return std::uint32_t{1} << point; }
inline constexpr std::uint32_t kVarianceFirstAndLast =
    variance_at(0) | variance_at(kHorizonPoints - 1);
inline constexpr std::uint32_t kVarianceAllPoints = (std::uint32_t{1} << kHorizonPoints) - 1;

// What happened to one sample offered to insert().
struct InsertOutcome {
  bool inserted = false;
  bool has_innovation = false;  // false for the first sample of an empty window
  // Of the entry appended (the sample, or the bin it joined, against the window without that bin).
  double residual = 0.0;    // y - predicted mean, unit
  double innovation = 0.0;  // residual / predictive std (incl. noise): ~N(0,1) if the model fits
  bool variance_clamped = false;  // round-off pushed the new diagonal below the noise floor
};

enum class WindowConfigError { kNone, kHyperparameters, kWindowSize, kSpacing };

// What insert() does with the oldest bin when a new bin takes the window over n_D bins.
enum class OldestBin {
  kDropNow,        // drop it inside insert(): the window never holds more than n_D bins
  kKeepUntilTrim,  // keep it until trim(), so a caller can move that O(n^2) drop to another
                   // cycle; the window holds n_D + 1 bins until then
};

class SlidingWindowGp {
 public:
  // window_samples in [2, kGpWindow]; min_spacing_s finite and >= 0.
  WindowConfigError configure(const QuasiPeriodicHyperparameters& h, int window_samples,
                              double min_spacing_s);
  bool configured() const { return configured_; }
  void reset();

  // Offers a sample. Rejected (inserted = false) if not configured, not finite, or not later
  // than the newest sample.
  // `stamp_s` is carried with the sample and only reported back (stamp_s(i)): the tracker time of
  // a sample whose GP input t_s is a phase time; omitted, it is t_s.
  // With OldestBin::kKeepUntilTrim, a new bin that finds the window already over n_D (trim() not
  // called since the last new bin) drops the oldest first, so the window never exceeds n_D + 1.
  InsertOutcome insert(double t_s, double y);
  InsertOutcome insert(double t_s, double y, double stamp_s,
                       OldestBin oldest = OldestBin::kDropNow);
  // Drops the oldest bin if the window holds more than n_D (after a kKeepUntilTrim insert) and
  // updates the solution: O(n^2), the cost insert() saved. False, and O(1), if nothing to drop.
  bool trim();

  // Posterior at t_first_s + k step_s, k < count (count <= kHorizonPoints).
  void predict(double t_first_s, double step_s, int count, std::uint32_t variance_mask,
               AxisPrediction& out) const;

  // Posterior mean and d mean / dt at t_s, as predict() gives them. With `cache`, t_s is a knot
  // that later calls ask for again (hermite_horizon.hpp): its kernel row is kept, updated through
  // inserts and drops (one exp() per appended entry), so a repeated call is O(n) with no exp().
  // Up to kCachedKnots knots are kept; a new one replaces the one used least recently.
  static constexpr int kCachedKnots = 6;
  void predict_at_knot(double t_s, bool cache, double& mean, double& mean_rate) const;

  // Log marginal likelihood of the centred window under the frozen hyperparameters.
  double log_marginal_likelihood() const;

  int size() const { return factor_.size(); }
  double time_s(int i) const { return times_s_[i]; }
  double stamp_s(int i) const { return stamps_s_[i]; }
  double value(int i) const { return values_[i]; }
  double window_mean() const { return mean_; }
  // Tracker samples averaged into entry i, and that entry's noise variance sn2 / count.
  int count(int i) const { return counts_[i]; }
  double noise_variance(int i) const { return kernel_.noise_variance() / counts_[i]; }
  const SlidingCholesky& factor() const { return factor_; }
  const QuasiPeriodicKernel& kernel() const { return kernel_; }
  int window_samples() const { return window_samples_; }

 private:
  static constexpr int kCapacity = SlidingCholesky::kCapacity;
  void refresh_mean();      // mean_ of the stored values
  void refresh_solution();  // mean_, z_ and alpha_ (one backward solve)
  // Stages of insert(): row_ = k(X, t_entry) of the stored samples (and the rotated sin / cos of
  // every sample in sin_next_ / cos_next_), the entry stored at `index`, the oldest entry dropped.
  // Without `values`, only the rotated sin / cos (insert() has the row already).
  void fill_kernel_row(double t_entry_s, bool values);
  void store_entry(int index, double t_entry_s, double y_entry, double stamp_entry_s, double u_new,
                   double w_new, int count);
  void drop_oldest_entry();

  // A knot's kernel row k(X, t_s) and its derivative d k / d t_s (predict_at_knot()).
  struct KnotRow {
    bool valid = false;
    double t_s = 0.0;
    std::uint32_t last_use = 0;
    double k[kCapacity];
    double dk[kCapacity];
  };
  // k(X, t_s) and d k / d t_s at all n entries (one sin/cos and one exp() pass in all): a
  // predicted point's or a knot's row; or entry i of a kept knot's row (one sin/cos, one exp()).
  void fill_prediction_row(double t_s, double* k, double* dk) const;
  void fill_knot_entry(KnotRow& row, int i) const;
  void invalidate_knots();

  QuasiPeriodicKernel kernel_;
  SlidingCholesky factor_;
  int window_samples_ = kGpWindow;
  double min_spacing_s_ = 0.0;
  bool configured_ = false;
  double newest_first_s_ = 0.0;   // time of the newest bin's first sample
  double newest_sample_s_ = 0.0;  // time of its last sample (inputs must increase)
  double mean_ = 0.0;
  double times_s_[kCapacity];
  double values_[kCapacity];
  double stamps_s_[kCapacity];
  int counts_[kCapacity];    // samples per bin
  double u_[kCapacity];      // L^-1 y, kept up to date through appends and drops in O(n)
  double w_[kCapacity];      // L^-1 1
  double z_[kCapacity];      // L^-1 (y - m) = u - m w
  double alpha_[kCapacity];  // K^-1 (y - m)
  // insert: kernel row, then L^-1 of it. It and k_star_ are aligned alike, so Eigen's vectorised
  // exp() takes the same entries by packet and the same by scalar in both: the gate's solve that
  // insert() reuses is then the one it would compute, to the bit.
  alignas(64) double row_[kCapacity];
  // sin / cos of pi (t_newest - t_i) / p for every sample i: rotated forward on each insert
  // (~360 rotations in a sample's life at 60 Hz: rounding stays ~1e-15), so neither insert nor
  // predict calls sin() per entry.
  double sin_newest_[kCapacity];
  double cos_newest_[kCapacity];
  double sin_next_[kCapacity];  // insert scratch
  double cos_next_[kCapacity];

  // predict() scratch (mutable: no result depends on it, except that insert() may copy the
  // solve v_ that point_solve_ describes instead of repeating it).
  alignas(64) mutable double k_star_[kCapacity];
  mutable double dk_star_[kCapacity];
  mutable double v_[kCapacity];

  // The last one-point predict() with variance: v_ = L^-1 k(X, t_s) for factor version `version`.
  struct PointSolve {
    bool valid = false;
    double t_s = 0.0;
    std::uint32_t version = 0;
  };
  std::uint32_t factor_version_ = 0;  // changes with every change of the factor
  mutable PointSolve point_solve_;

  mutable KnotRow knots_[kCachedKnots];
  mutable std::uint32_t knot_clock_ = 0;  // counts predict_at_knot() calls, for last_use
};

}  // namespace needle::gp
