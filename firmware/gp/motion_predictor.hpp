#pragma once
// Six independent GPs (x, y, z, rx, ry, rz relative to p_goal, see pose_coordinates.hpp) fed by
// the tracker and asked, every control cycle, for the horizon's reference motion.
//
// Per 5 ms cycle, without heap: add_sample() for each tracker sample that arrived (validated:
// flag, NaN/inf, range, increasing time), then predict_horizon(). last_innovation() is the
// standardised one-step prediction residual of the last accepted sample per axis: with frozen
// hyperparameters the posterior variance does not depend on the data, so this residual (not the
// variance) tells the supervisor whether the motion still follows the model.
//
// About 1.4 MB: allocate it statically (or on the heap at start-up), never on a thread stack.
#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "firmware/common/dimensions.hpp"
#include "firmware/gp/breathing_phase_clock.hpp"
#include "firmware/gp/hermite_horizon.hpp"
#include "firmware/gp/lagged_autoregression.hpp"
#include "firmware/gp/pose_coordinates.hpp"
#include "firmware/gp/prediction_stack.hpp"
#include "firmware/gp/quasi_periodic_kernel.hpp"
#include "firmware/gp/sliding_window_gp.hpp"

namespace needle::gp {

struct MotionPredictorConfig {
  std::array<QuasiPeriodicHyperparameters, kGpOutputs> axes;  // x, y, z in mm; rx, ry, rz in deg
  int window_samples = kGpWindow;                             // n_D
  double min_spacing_s =
      0.050;         // bin width: 200 bins then span >= 10 s, 2.5 breaths (sliding_window_gp.hpp)
  TrackedPose goal;  // p_goal in the tracker frame
  double max_offset_mm = 100.0;    // samples farther from p_goal are rejected
  double max_rotation_deg = 45.0;  // relative rotations larger than this are rejected
  // predict_horizon(): exact GP at knots 50 ms apart, their kernel rows kept from cycle to cycle,
  // cubic Hermite between (hermite_horizon.hpp); false evaluates the GP at every point.
  bool interpolate_horizon = true;
  // A new bin brings O(n^2) jobs: each axis's drop of its oldest bin and the autoregressions'
  // refit (the stack's record of its next prediction is O(n) and made at once). With
  // deferred_work add_sample() leaves them to deferred_step(), one per call: a control loop
  // calling it every cycle (Ts) spreads them over seven cycles (bins open at most every
  // min_spacing_s, ten cycles at 50 ms) and keeps them out of the cycles that insert a sample
  // while the cycles left before the next bin suffice. false: add_sample() runs them itself.
  bool deferred_work = false;
  // The mean: the GPs stacked with lagged autoregressions, weighted by their recent errors at
  // stack.horizon_s (lagged_autoregression.hpp, prediction_stack.hpp). Disabled: the GPs alone.
  // The latent variance is the GPs' either way.
  AutoregressionConfig autoregression;
  StackConfig stack;
  // GP input = breathing phase time (breathing_phase_clock.hpp); disabled by default. The
  // hyperparameters must have been fitted with the same clock (codegen's fit does).
  PhaseClockConfig phase_clock;
};

enum class PredictorConfigError {
  kNone,
  kAxisHyperparameters,
  kWindowSize,
  kSpacing,
  kGoal,
  kLimits,
  kPhaseClock,
  kAutoregression
};

struct PredictorConfigResult {
  PredictorConfigError error = PredictorConfigError::kNone;
  int axis = -1;  // for kAxisHyperparameters
  HyperparameterError hyperparameter_error = HyperparameterError::kNone;
  bool ok() const { return error == PredictorConfigError::kNone; }
};

struct TrackerSample {
  double t_s = 0.0;  // measurement time on the tracker clock
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d abc_deg = Eigen::Vector3d::Zero();  // KUKA A, B, C
  bool valid = false;  // the tracker's own validity flag (marker visible, fit residual ok)
};

enum class SampleVerdict {
  kAccepted,
  kNotConfigured,
  kFlaggedInvalid,
  kNotFinite,
  kOutOfRange,
  kNotIncreasing
};

struct HorizonPrediction {
  double t_first_s = 0.0;
  double step_s = kSamplePeriod_s;
  // Column k is horizon point k (t_first_s + k step_s); rows are the six coordinates.
  Eigen::Matrix<double, kGpOutputs, kHorizonPoints> mean;
  Eigen::Matrix<double, kGpOutputs, kHorizonPoints> mean_rate;        // per second
  Eigen::Matrix<double, kGpOutputs, kHorizonPoints> latent_variance;  // NaN where not requested
};

struct PredictorCounters {
  std::uint32_t accepted = 0;
  std::uint32_t rejected = 0;
  std::uint32_t variance_clamps = 0;
};

class MotionPredictor {
 public:
  PredictorConfigResult configure(const MotionPredictorConfig& config);
  bool configured() const { return configured_; }
  // Empties the windows, keeps the configuration.
  void reset();

  SampleVerdict add_sample(const TrackerSample& sample);
  // The same for samples already expressed as coordinates relative to p_goal.
  SampleVerdict add_coordinates(double t_s, const Coordinates& coordinates);

  // With deferred_work, one pending job: drops the oldest bin of the first axis whose window is
  // over n_D, else refits the autoregressions. A control loop calls it once per cycle;
  // `cycle_inserted_samples` (that cycle already paid add_sample()'s inserts) makes the job wait
  // for a quieter cycle unless the jobs need every cycle left before the next bin can open
  // (min_spacing_s of GP input time at the phase clock's rate); a bin that opens with a drop
  // still pending drops first (sliding_window_gp.hpp), so lateness costs time, never
  // correctness. False, and O(1), if nothing is pending or it waits (always without
  // deferred_work).
  bool deferred_step(bool cycle_inserted_samples = false);

  // Horizon points t_first_s + k Ts, k = 0..N: t_first_s is "now" on the tracker clock (the
  // newest sample's time plus the measurement latency when a sample just arrived).
  void predict_horizon(double t_first_s, HorizonPrediction& out,
                       std::uint32_t variance_mask = kVarianceFirstAndLast) const;

  // Standardised innovation of the last accepted sample, per axis (valid if has_innovation()).
  const Coordinates& last_innovation() const { return innovation_; }
  bool has_innovation() const { return has_innovation_; }
  // Window log marginal likelihood per axis (another model-fit signal).
  Coordinates window_log_likelihood() const;

  // The stack's weights per axis (column 0 the GP; GP alone while the autoregression is disabled
  // or not yet scored), and whether the autoregressions are fitted.
  const StackWeights& stack_weights() const { return stack_.weights(); }
  bool autoregression_ready() const { return ar_.ready(); }

  // Bins in axis 0's window (with deferred_work, an axis holds one more until it is trimmed).
  int window_size() const { return axes_[0].size(); }
  // True once the window holds n_D samples.
  bool ready() const { return configured_ && window_size() >= config_.window_samples; }
  double newest_sample_time_s() const;
  const PredictorCounters& counters() const { return counters_; }
  // The axes work in phase time (= tracker time when the clock is disabled): ask them at
  // phase_time(t), and scale their rates by phase_clock().rate(); axis(i).stamp_s(j) is the
  // tracker time of window sample j.
  const SlidingWindowGp& axis(int i) const { return axes_[static_cast<std::size_t>(i)]; }
  double phase_time(double t_s) const { return clock_.phase_time(t_s); }
  const BreathingPhaseClock& phase_clock() const { return clock_; }
  const MotionPredictorConfig& config() const { return config_; }

 private:
  SampleVerdict reject(SampleVerdict verdict);
  void after_insert();  // the autoregressions' rows and the stack's scores when a bin opened
  void record_stack_prediction();
  // GP mean of axis i at input time s: by the horizon's kept knots (hermite_horizon.hpp) when
  // interpolate_horizon, else exact.
  double gp_mean(int axis, double s) const;
  int pending_drops() const;  // axes whose window holds a bin over n_D
  bool run_job();             // one drop, else the refit; false if none is pending
  // Blends the autoregressions into the GPs' mean and rate in `out` by the stack's weights.
  void stack_horizon(HorizonPrediction& out) const;

  MotionPredictorConfig config_;
  std::array<SlidingWindowGp, kGpOutputs> axes_;
  BreathingPhaseClock clock_;
  double newest_t_s_ = -1e300;  // tracker time of the newest accepted sample
  Coordinates innovation_ = Coordinates::Zero();
  bool has_innovation_ = false;
  bool configured_ = false;
  PredictorCounters counters_;
  LaggedAutoregression ar_;
  PredictionStack stack_;
  bool refit_pending_ = false;
  int steps_since_new_bin_ = 0;  // deferred_step() calls since the newest bin opened
  mutable KnotOffsets knots_;
  mutable AxisPrediction axis_prediction_;
  mutable AxisPrediction axis_point_;
};

}  // namespace needle::gp
