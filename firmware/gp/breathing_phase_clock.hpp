#pragma once
// Breathing phase clock: the GP's input is phase time s instead of wall time t.
//
// Why: the quasi-periodic kernel has a frozen period p, but a patient's breathing period wanders
// (5 % over ~10 s in the default scenario). With a 6 s window the kernel then aligns the signal
// with where it was one *assumed* period ago, off by up to a few hundred ms on a 10 mm flank;
// on synthetic breathing that doubled the 150 ms prediction error (0.146 vs 0.085 mm rms, x axis,
// measured with a NumPy model before this was written). Re-fitting p online would need a full
// refactorisation of every window; warping time does not: each sample gets its phase stamp once,
// on arrival, and the window never changes.
//
//   ds/dt = p_ref / p_est(t),   s continuous and strictly increasing,
//
// where p_est is the period measured on the reference axis (the axis with the most motion) as
// the interval between successive crossings of its running mean in the same direction (upward
// and downward crossings each give an interval, so the estimate is refreshed every half cycle).
// A Schmitt trigger keeps noise from making crossings: a crossing counts only as part of a full
// swing from beyond -h to beyond +h (or back), and is timed where the swing crossed the mean; an
// interval outside [0.75, 1.33] x p_est (a missed crossing in a gap, a cough) is ignored. In
// phase time every breath lasts p_ref, the period the kernel was fitted with (the offline fit
// warps its trace with this same clock), so the kernel's periodic part stays aligned.
//
// Derivatives: d mean / dt = (d mean / ds) (ds/dt); predict at s(t) = s_last + (t - t_last) rate.
// Disabled (reference_period_s = 0), s = t exactly: the predictor is the plain GP of the oracles.
//
// Fixed-size, no heap; observe() is O(1).
namespace needle::gp {

struct PhaseClockConfig {
  double reference_period_s = 0.0;  // p_ref; 0 disables the clock (s = t)
  int reference_axis = 0;           // coordinate that drives it (0..5)
  double mean_time_constant_s =
      0.0;                           // running mean/variance; 0: 2 p_ref (ripple ~8 % of the swing)
  double hysteresis_fraction = 0.2;  // arm threshold as a fraction of the running std ...
  double min_hysteresis = 0.0;       // ... but at least this (the axis unit): ~5 noise sd
  // Low-pass on the reference value before crossing detection: its delay is the same at both
  // ends of an interval and cancels, its noise reduction sharpens the crossing times.
  double prefilter_time_constant_s = 0.06;
  double estimate_gain = 0.5;  // p_est += gain (interval - p_est) per accepted interval
};

enum class PhaseClockConfigError { kNone, kPeriod, kAxis, kTimeConstant, kHysteresis };

// Checks a configuration (a disabled one is valid).
PhaseClockConfigError validate(const PhaseClockConfig& config);

class BreathingPhaseClock {
 public:
  // The configuration must have passed validate(); resets the clock.
  void configure(const PhaseClockConfig& config);
  void reset();
  bool enabled() const { return config_.reference_period_s > 0.0; }

  // Phase time of a sample at t_s (strictly later than the previous one) with the reference
  // axis's value, then updates the period estimate with it. Inputs must be finite (validated by
  // the caller).
  double observe(double t_s, double reference_value);
  // Phase time of any t at or after the last observed sample (extrapolated at the current rate).
  double phase_time(double t_s) const;
  // ds/dt now.
  double rate() const { return rate_; }
  // Current period estimate (p_ref until two crossings in the same direction were seen).
  double period_estimate_s() const { return period_s_; }
  // Crossing intervals accepted / ignored (out of band) so far.
  unsigned accepted_intervals() const { return accepted_; }
  unsigned ignored_intervals() const { return ignored_; }

 private:
  void on_crossing(double t_cross_s, bool upward);

  PhaseClockConfig config_;
  bool started_ = false;
  double t_last_s_ = 0.0;
  double s_last_ = 0.0;
  double value_last_ = 0.0;  // previous (filtered) sample minus the running mean at that time
  double filtered_ = 0.0;
  double mean_ = 0.0;
  double variance_ = 0.0;
  double period_s_ = 0.0;
  double rate_ = 1.0;
  bool armed_up_ = false;                           // went below -h since the last upward swing
  bool armed_down_ = false;                         // went above +h since the last downward swing
  bool pending_up_ = false, pending_down_ = false;  // a mean crossing inside the current swing
  double pending_up_s_ = 0.0, pending_down_s_ = 0.0;
  bool have_up_ = false, have_down_ = false;
  double last_up_s_ = 0.0, last_down_s_ = 0.0;
  unsigned accepted_ = 0, ignored_ = 0;
  unsigned long samples_ = 0;
};

}  // namespace needle::gp
