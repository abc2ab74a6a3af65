#pragma once
// gp_eval's engine: walks a trace causally; at every sample time t (from the scoring start on)
// predicts the value at t + H from samples up to t only, and scores it against the trace (or a
// noise-free truth trace) at t + H, linearly interpolated between neighbouring samples and
// skipped across gaps (neighbours more than 2.5 median intervals apart). "gp" is the firmware
// MotionPredictor itself; the baselines (codegen/gp/baseline_predictors.hpp: hold, linear,
// kalman, ar, ar_xyz) are computed in the same run and scored on exactly the same samples, each
// tuned on the fit interval only. All predictors work in the same coordinates (relative to the
// first pose); errors are taken in the trace's own columns (angle differences wrapped to
// (-180, 180]). The first fit_s seconds are never scored (with --params too: the baselines tune
// there).
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "codegen/gp/trace_fit.hpp"
#include "codegen/trace/trace.hpp"

namespace needle::codegen {

struct EvalOptions {
  double horizon_ms = 150.0;
  std::optional<GpParameterSet> parameters;  // without: fit on the first fit.fit_s seconds
  std::optional<TraceFit> fitted;  // a fit_trace() result of this trace to reuse (batch runs)
  TraceFitOptions fit;
  bool baselines = true;  // false: hold and linear only (faster)
  bool gp_only = false;   // the GPs without the autoregressions (MotionPredictorConfig)
};

struct AxisScore {
  double rmse = 0.0;
  double max = 0.0;
  long count = 0;
};

struct PredictorScore {
  std::string name;
  std::string choice;           // tuning chosen on the fit interval (baselines)
  std::vector<AxisScore> axes;  // one per trace column (x_mm .. c_deg)
  double rmse_3d = 0.0;         // sqrt(mean |position error|^2), mm
  int k = 0;                    // linear extrapolation only
};

// What the controller's predictor did on this trace.
struct PredictorState {
  bool phase_clock_enabled = false;
  std::string phase_clock_note;  // why it is off, if it is
  double reference_period_s = 0.0;
  double final_period_estimate_s = 0.0;
  unsigned accepted_intervals = 0, ignored_intervals = 0;
  std::vector<std::string> fit_warnings;  // "<axis>: <warning>" of the fitted axes
};

struct EvalResult {
  double horizon_ms = 0.0;
  std::vector<std::string> axis_names;
  PredictorScore gp, hold, linear;
  std::vector<PredictorScore> baselines;  // hold, linear, kalman, ar, ar_xyz (or hold, linear)
  std::string best_baseline;              // lowest rmse_3d
  double gp_to_best_baseline = 0.0;       // gp.rmse_3d / best baseline's
  // Fraction of gp errors inside the controller's band, +-2 sd with sd^2 = scale (latent variance
  // + noise variance) and the scale calibrated on the errors known so far
  // (firmware/gp/band_calibration.hpp), per column; and inside the model's own band (scale 1).
  std::vector<double> band_2sigma_fraction;
  std::vector<double> band_2sigma_fraction_model;
  PredictorState state;
  double gp_cycle_us_mean = 0.0;  // add_sample + 31-point horizon, 6 axes
  double score_begin_s = 0.0;
  bool against_truth = false;
  std::optional<TraceFit> fit;
  GpParameterSet parameters;
  // Per scored sample (for reliability plots): gp error and predicted sd (noise included; the
  // calibrated band's and the model's), per column.
  std::vector<std::vector<double>> gp_errors, gp_sd, gp_sd_model;
  std::vector<double> scored_t_s;  // time of each scored sample
  std::vector<std::vector<double>>
      baseline_errors;  // [sample][baseline * axes + axis], same coordinates
};

// Throws std::invalid_argument on unusable input (too short, truth without the trace's columns).
EvalResult evaluate(const Trace& trace, const Trace* truth, const EvalOptions& options);

// {"horizon_ms": H, "predictors": {"gp": {"x_mm": {"rmse", "max"}, ..., "rmse_3d"}, "hold": ..,
//  "linear": {.., "k": K}, "kalman": .., "ar": .., "ar_xyz": ..}, "best_baseline": ..,
//  "gp_to_best_baseline": .., "band_2sigma_fraction": {"x_mm": ..},
//  "band_2sigma_fraction_model": {"x_mm": ..}, "predictor_state": {...},
//  "gp_cycle_us_mean": ..}
nlohmann::json to_json(const EvalResult& result);
std::string to_table(const EvalResult& result);

// Batch comparison: one row per trace and horizon, then mean and worst per predictor.
struct BatchEntry {
  std::string trace;
  std::vector<EvalResult> by_horizon;  // one per horizon, in the order asked
};
std::string batch_table(const std::vector<BatchEntry>& entries);
nlohmann::json batch_json(const std::vector<BatchEntry>& entries);

}  // namespace needle::codegen
