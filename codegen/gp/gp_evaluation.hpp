#pragma once
// gp_eval's engine: walks a trace causally; at every sample time t (from the scoring start on)
// predicts the value at t + H from samples up to t only, and scores it against the trace (or a
// noise-free truth trace) at t + H, linearly interpolated between neighbouring samples and
// skipped across gaps (neighbours more than 2.5 median intervals apart). The GP is the firmware
// MotionPredictor itself; the baselines are last value held and least-squares linear
// extrapolation through the last k samples, k = 2..10, the best k reported. All predictors work
// in the same coordinates (relative to the first pose); errors are taken in the trace's own
// columns (angle differences wrapped to (-180, 180]).
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "codegen/gp/trace_fit.hpp"
#include "codegen/trace/trace.hpp"

namespace needle::codegen {

struct EvalOptions {
  double horizon_ms = 150.0;
  std::optional<GpParameterSet> parameters;  // without: fit on the first fit.fit_s seconds
  TraceFitOptions fit;
};

struct AxisScore {
  double rmse = 0.0;
  double max = 0.0;
  long count = 0;
};

struct PredictorScore {
  std::vector<AxisScore> axes;  // one per trace column (x_mm .. c_deg)
  int k = 0;                    // linear extrapolation only
};

struct EvalResult {
  double horizon_ms = 0.0;
  std::vector<std::string> axis_names;
  PredictorScore gp, hold, linear;
  std::vector<PredictorScore> linear_by_k;  // k = 2..10
  double gp_cycle_us_mean = 0.0;            // add_sample + 31-point horizon, 6 axes
  double score_begin_s = 0.0;
  bool against_truth = false;
  std::optional<TraceFit> fit;
  GpParameterSet parameters;
};

// Throws std::invalid_argument on unusable input (too short, truth without the trace's columns).
EvalResult evaluate(const Trace& trace, const Trace* truth, const EvalOptions& options);

// {"horizon_ms": H, "predictors": {"gp": {"x_mm": {"rmse", "max"}, ...}, "hold": {..},
//  "linear": {.., "k": K}}, "gp_cycle_us_mean": ..}
nlohmann::json to_json(const EvalResult& result);
std::string to_table(const EvalResult& result);

}  // namespace needle::codegen
