#include "codegen/gp/gp_evaluation.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "codegen/gp/baseline_predictors.hpp"
#include "firmware/gp/band_calibration.hpp"
#include "firmware/gp/motion_predictor.hpp"

namespace needle::codegen {
namespace {

using Row = std::array<double, 6>;

double wrap_deg(double a) {
  double w = std::fmod(a + 180.0, 360.0);
  if (w <= 0.0) w += 360.0;
  return w - 180.0;
}

// Coordinates -> the trace's own columns (positions, KUKA A, B, C).
Row to_row(const gp::TrackedPose& reference, const gp::Coordinates& c, bool angles) {
  Row r{};
  const gp::TrackedPose pose = gp::pose_from_coordinates(reference, c);
  for (int a = 0; a < 3; ++a) r[static_cast<std::size_t>(a)] = pose.position_mm(a);
  if (angles)
    for (int a = 0; a < 3; ++a) r[static_cast<std::size_t>(3 + a)] = pose.abc_deg(a);
  return r;
}

// Linear interpolation of the reference trace at t; empty across gaps or outside.
class Reference {
 public:
  explicit Reference(const Trace& trace) : trace_(trace) {
    std::vector<double> d;
    for (std::size_t i = 1; i < trace.size(); ++i) d.push_back(trace.t_s[i] - trace.t_s[i - 1]);
    if (d.empty()) throw std::invalid_argument("reference trace has fewer than two samples");
    std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
    max_interval_s_ = 2.5 * d[d.size() / 2];
  }
  std::optional<Row> at(double t) const {
    const auto it = std::lower_bound(trace_.t_s.begin(), trace_.t_s.end(), t);
    if (it == trace_.t_s.end()) return std::nullopt;
    const auto j = static_cast<std::size_t>(it - trace_.t_s.begin());
    Row r{};
    if (*it == t) {
      for (int a = 0; a < trace_.axis_count(); ++a)
        r[static_cast<std::size_t>(a)] = trace_.value(j, a);
      return r;
    }
    if (j == 0) return std::nullopt;
    const double t0 = trace_.t_s[j - 1];
    const double t1 = trace_.t_s[j];
    if (t1 - t0 > max_interval_s_) return std::nullopt;
    const double f = (t - t0) / (t1 - t0);
    for (int a = 0; a < trace_.axis_count(); ++a) {
      const double v0 = trace_.value(j - 1, a);
      const double v1 = trace_.value(j, a);
      r[static_cast<std::size_t>(a)] =
          a < 3 ? v0 + f * (v1 - v0) : wrap_deg(v0 + f * wrap_deg(v1 - v0));
    }
    return r;
  }

 private:
  const Trace& trace_;
  double max_interval_s_ = 0.0;
};

struct Accumulator {
  std::array<double, 6> sum_squares{};
  std::array<double, 6> max{};
  long count = 0;
  void add(const Row& predicted, const Row& reference, int axes) {
    for (int a = 0; a < axes; ++a) {
      const auto i = static_cast<std::size_t>(a);
      const double e = a < 3 ? predicted[i] - reference[i] : wrap_deg(predicted[i] - reference[i]);
      sum_squares[i] += e * e;
      max[i] = std::max(max[i], std::abs(e));
    }
    ++count;
  }
  PredictorScore score(const std::string& name, int axes) const {
    PredictorScore s;
    s.name = name;
    double position = 0.0;
    for (int a = 0; a < axes; ++a) {
      const auto i = static_cast<std::size_t>(a);
      s.axes.push_back({count > 0 ? std::sqrt(sum_squares[i] / static_cast<double>(count)) : 0.0,
                        max[i], count});
      if (a < 3) position += sum_squares[i];
    }
    s.rmse_3d = count > 0 ? std::sqrt(position / static_cast<double>(count)) : 0.0;
    return s;
  }
};

bool all_finite(const gp::Coordinates& c, int axes) { return c.head(axes).allFinite(); }

PredictorState predictor_state(const EvalResult& r, const EvalOptions& options,
                               const gp::MotionPredictor& predictor) {
  PredictorState s;
  const gp::BreathingPhaseClock& clock = predictor.phase_clock();
  s.phase_clock_enabled = clock.enabled();
  s.reference_period_s = r.parameters.phase_clock.reference_period_s;
  s.final_period_estimate_s = clock.period_estimate_s();
  s.accepted_intervals = clock.accepted_intervals();
  s.ignored_intervals = clock.ignored_intervals();
  if (!s.phase_clock_enabled) {
    if (options.parameters)
      s.phase_clock_note = "off: the parameter file has no phase clock";
    else if (!options.fit.phase_clock)
      s.phase_clock_note = "off: --no-phase-clock";
    else
      s.phase_clock_note = "off: no period found in the fit interval";
  }
  if (r.fit) {
    for (int a = 0; a < kGpOutputs; ++a) {
      if (!r.parameters.fitted[static_cast<std::size_t>(a)]) continue;
      for (const std::string& w : r.fit->axes[static_cast<std::size_t>(a)].warnings)
        s.fit_warnings.push_back(std::string(gp_axis_name(a)) + ": " + w);
    }
  }
  return s;
}

gp::Coordinates row_coordinates(const gp::TrackedPose& reference, const Row& row, bool angles) {
  gp::TrackedPose pose;
  for (int a = 0; a < 3; ++a) pose.position_mm(a) = row[static_cast<std::size_t>(a)];
  if (angles)
    for (int a = 0; a < 3; ++a) pose.abc_deg(a) = row[static_cast<std::size_t>(3 + a)];
  return gp::relative_coordinates(reference, pose);
}

// The header fields of a result and the parameters (given, reused or fitted now).
EvalResult prepare_result(const Trace& trace, const Trace* truth, const EvalOptions& options) {
  if (trace.size() < 100) throw std::invalid_argument("trace too short to evaluate");
  if (truth != nullptr && truth->has_angles != trace.has_angles) {
    throw std::invalid_argument("truth trace must have the same columns as the trace");
  }
  if (!(options.horizon_ms >= 0.0) || options.horizon_ms > 10000.0)
    throw std::invalid_argument("horizon must be in [0, 10000] ms");
  EvalResult result;
  result.horizon_ms = options.horizon_ms;
  result.against_truth = truth != nullptr;
  for (int a = 0; a < trace.axis_count(); ++a) result.axis_names.emplace_back(Trace::axis_name(a));
  if (options.parameters) {
    result.parameters = *options.parameters;
  } else if (options.fitted) {
    result.fit = *options.fitted;
    result.parameters = result.fit->parameters;
  } else {
    result.fit = fit_trace(trace, options.fit);
    result.parameters = result.fit->parameters;
  }
  result.score_begin_s = trace.t_s.front() + options.fit.fit_s;
  return result;
}

std::unique_ptr<gp::MotionPredictor> make_predictor(const GpParameterSet& parameters,
                                                    const gp::TrackedPose& reference,
                                                    const EvalOptions& options) {
  gp::MotionPredictorConfig config = predictor_config(parameters, reference);
  config.stack.horizon_s = options.horizon_ms * 1e-3;  // weighed at the scored lead
  config.autoregression.enabled = !options.gp_only;
  config.max_offset_mm = 1e4;
  config.max_rotation_deg = 90.0;
  auto predictor = std::make_unique<gp::MotionPredictor>();
  if (!predictor->configure(config).ok())
    throw std::invalid_argument("GP parameters rejected by the firmware predictor");
  return predictor;
}

BaselineOptions baseline_options_for(const Trace& trace, const EvalResult& result,
                                     const EvalOptions& options) {
  BaselineOptions baseline_options;
  baseline_options.horizon_s = options.horizon_ms * 1e-3;
  baseline_options.fit_end_s = result.score_begin_s;
  baseline_options.select_begin_s = trace.t_s.front() + std::min(20.0, options.fit.fit_s / 3.0);
  baseline_options.axes = trace.axis_count();
  baseline_options.hold_and_linear_only = !options.baselines;
  return baseline_options;
}

// Latent plus noise variance of horizon point 0, per axis.
gp::Coordinates predictive_variance(const gp::MotionPredictor& predictor,
                                    const gp::HorizonPrediction& horizon) {
  gp::Coordinates v;
  for (int a = 0; a < kGpOutputs; ++a)
    v(a) = horizon.latent_variance(a, 0) + predictor.axis(a).kernel().noise_variance();
  return v;
}

// What the scored samples add up to: each predictor's errors, the GP's band hits, cycle time.
struct ScoreSums {
  Accumulator gp;
  std::vector<Accumulator> baselines;
  std::array<long, 6> inside_band{}, inside_model_band{};
  double cycle_us = 0.0;
  long cycles = 0;
};

// One scored sample i: every predictor against the target, and the GP's errors against its band
// in the predictor's own coordinates (model_variance: latent + noise, horizon point 0).
void score_sample(const Trace& trace, std::size_t i, const gp::TrackedPose& reference,
                  const Row& target, const gp::HorizonPrediction& horizon,
                  const gp::Coordinates& model_variance, const gp::Coordinates& variance_scale,
                  const std::vector<BaselinePrediction>& baselines, ScoreSums& sums,
                  EvalResult& result) {
  const int axes = trace.axis_count();
  sums.gp.add(to_row(reference, horizon.mean.col(0), trace.has_angles), target, axes);
  for (std::size_t b = 0; b < baselines.size(); ++b)
    sums.baselines[b].add(to_row(reference, baselines[b].prediction[i], trace.has_angles), target,
                          axes);
  const gp::Coordinates target_c = row_coordinates(reference, target, trace.has_angles);
  std::vector<double> errors, sds, model_sds;
  for (int a = 0; a < axes; ++a) {
    const double e = horizon.mean(a, 0) - target_c(a);
    const double model_sd = std::sqrt(model_variance(a));
    const double sd = std::sqrt(variance_scale(a)) * model_sd;
    if (std::abs(e) <= 2.0 * sd) ++sums.inside_band[static_cast<std::size_t>(a)];
    if (std::abs(e) <= 2.0 * model_sd) ++sums.inside_model_band[static_cast<std::size_t>(a)];
    errors.push_back(e);
    sds.push_back(sd);
    model_sds.push_back(model_sd);
  }
  std::vector<double> others;
  for (const BaselinePrediction& b : baselines)
    for (int a = 0; a < axes; ++a) others.push_back(b.prediction[i](a) - target_c(a));
  result.baseline_errors.push_back(std::move(others));
  result.scored_t_s.push_back(trace.t_s[i]);
  result.gp_errors.push_back(std::move(errors));
  result.gp_sd.push_back(std::move(sds));
  result.gp_sd_model.push_back(std::move(model_sds));
}

// Every predictor's scores from the sums; the best baseline and the GP's ratio to it.
void summarise_scores(const ScoreSums& sums, const std::vector<BaselinePrediction>& baselines,
                      int axes, EvalResult& result) {
  if (sums.gp.count == 0)
    throw std::invalid_argument("no sample could be scored (trace shorter than fit + horizon?)");
  result.gp = sums.gp.score("gp", axes);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t b = 0; b < baselines.size(); ++b) {
    PredictorScore s = sums.baselines[b].score(baselines[b].name, axes);
    s.choice = baselines[b].choice;
    s.k = baselines[b].k;
    if (s.name == "hold") result.hold = s;
    if (s.name == "linear") result.linear = s;
    if (s.rmse_3d < best) {
      best = s.rmse_3d;
      result.best_baseline = s.name;
    }
    result.baselines.push_back(std::move(s));
  }
  result.gp_to_best_baseline = best > 0.0 ? result.gp.rmse_3d / best : 0.0;
  for (int a = 0; a < axes; ++a) {
    const auto count = static_cast<double>(sums.gp.count);
    result.band_2sigma_fraction.push_back(
        static_cast<double>(sums.inside_band[static_cast<std::size_t>(a)]) / count);
    result.band_2sigma_fraction_model.push_back(
        static_cast<double>(sums.inside_model_band[static_cast<std::size_t>(a)]) / count);
  }
  result.gp_cycle_us_mean =
      sums.cycles > 0 ? sums.cycle_us / static_cast<double>(sums.cycles) : 0.0;
}

}  // namespace

EvalResult evaluate(const Trace& trace, const Trace* truth, const EvalOptions& options) {
  EvalResult result = prepare_result(trace, truth, options);
  const int axes = trace.axis_count();
  const gp::TrackedPose reference = trace_pose(trace, 0);
  const std::unique_ptr<gp::MotionPredictor> predictor =
      make_predictor(result.parameters, reference, options);
  auto horizon = std::make_unique<gp::HorizonPrediction>();

  const std::vector<gp::Coordinates> coordinates = trace_coordinates(trace, reference);
  const Reference scoring(truth != nullptr ? *truth : trace);
  const double h_s = options.horizon_ms * 1e-3;
  const std::vector<BaselinePrediction> baselines =
      baseline_predictions(trace.t_s, coordinates, baseline_options_for(trace, result, options));

  // The band as the controller calibrates it, on this predictor's errors known at each time. It
  // starts cold at the scoring start, as a controller started then with these hyperparameters
  // would: errors inside the fit interval are in-sample for the hyperparameters.
  gp::BandCalibration band;
  band.configure(gp::BandCalibrationConfig{});
  ScoreSums sums;
  sums.baselines.resize(baselines.size());
  for (std::size_t i = 0; i < trace.size(); ++i) {
    const double t = trace.t_s[i];
    const auto start = std::chrono::steady_clock::now();
    const bool accepted =
        predictor->add_coordinates(t, coordinates[i]) == gp::SampleVerdict::kAccepted;
    predictor->predict_horizon(t + h_s, *horizon);
    const auto stop = std::chrono::steady_clock::now();
    if (accepted) band.observe(t, coordinates[i]);
    const gp::Coordinates variance_scale = band.variance_scale();
    const gp::Coordinates model_variance = predictive_variance(*predictor, *horizon);
    if (predictor->ready() && t >= result.score_begin_s)
      band.record(t + h_s, horizon->mean.col(0), model_variance);
    if (!predictor->ready()) continue;
    sums.cycle_us += std::chrono::duration<double, std::micro>(stop - start).count();
    ++sums.cycles;
    if (t < result.score_begin_s) continue;
    const std::optional<Row> target = scoring.at(t + h_s);
    if (!target) continue;
    bool every_baseline = true;
    for (const BaselinePrediction& b : baselines)
      every_baseline = every_baseline && all_finite(b.prediction[i], axes);
    if (!every_baseline) continue;  // the same samples for every predictor
    score_sample(trace, i, reference, *target, *horizon, model_variance, variance_scale, baselines,
                 sums, result);
  }
  summarise_scores(sums, baselines, axes, result);
  result.state = predictor_state(result, options, *predictor);
  return result;
}

nlohmann::json to_json(const EvalResult& r) {
  auto scores = [&](const PredictorScore& s) {
    nlohmann::json j = nlohmann::json::object();
    for (std::size_t a = 0; a < s.axes.size(); ++a)
      j[r.axis_names[a]] = {{"rmse", s.axes[a].rmse}, {"max", s.axes[a].max}};
    j["rmse_3d"] = s.rmse_3d;
    if (!s.choice.empty()) j["choice"] = s.choice;
    if (s.name == "linear") j["k"] = s.k;
    return j;
  };
  nlohmann::json predictors = {{"gp", scores(r.gp)}};
  for (const PredictorScore& s : r.baselines) predictors[s.name] = scores(s);
  nlohmann::json band = nlohmann::json::object(), model_band = nlohmann::json::object();
  for (std::size_t a = 0; a < r.band_2sigma_fraction.size(); ++a) {
    band[r.axis_names[a]] = r.band_2sigma_fraction[a];
    model_band[r.axis_names[a]] = r.band_2sigma_fraction_model[a];
  }
  const PredictorState& st = r.state;
  nlohmann::json state = {{"phase_clock", st.phase_clock_enabled},
                          {"reference_period_s", st.reference_period_s},
                          {"final_period_estimate_s", st.final_period_estimate_s},
                          {"accepted_intervals", st.accepted_intervals},
                          {"ignored_intervals", st.ignored_intervals},
                          {"fit_warnings", st.fit_warnings}};
  if (!st.phase_clock_note.empty()) state["phase_clock_note"] = st.phase_clock_note;
  return {{"horizon_ms", r.horizon_ms},
          {"scored_samples", r.gp.axes.empty() ? 0L : r.gp.axes[0].count},
          {"predictors", predictors},
          {"best_baseline", r.best_baseline},
          {"gp_to_best_baseline", r.gp_to_best_baseline},
          {"band_2sigma_fraction", band},
          {"band_2sigma_fraction_model", model_band},
          {"predictor_state", state},
          {"gp_cycle_us_mean", r.gp_cycle_us_mean}};
}

std::string to_table(const EvalResult& r) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line,
                "%.0f ms ahead, scored against the %s from t = %.1f s, %ld samples (same for every "
                "predictor)\n",
                r.horizon_ms, r.against_truth ? "noise-free truth" : "measurements",
                r.score_begin_s, r.gp.axes.empty() ? 0L : r.gp.axes[0].count);
  out << line;
  std::snprintf(line, sizeof line, "%-8s", "rmse");
  out << line;
  for (const std::string& name : r.axis_names) {
    std::snprintf(line, sizeof line, " %9s", name.c_str());
    out << line;
  }
  out << "        3d  tuning (fit interval)\n";
  std::vector<const PredictorScore*> rows{&r.gp};
  for (const PredictorScore& s : r.baselines) rows.push_back(&s);
  for (const PredictorScore* s : rows) {
    std::snprintf(line, sizeof line, "%-8s", s->name.c_str());
    out << line;
    for (const AxisScore& a : s->axes) {
      std::snprintf(line, sizeof line, " %9.4f", a.rmse);
      out << line;
    }
    std::snprintf(line, sizeof line, " %9.4f  %s\n", s->rmse_3d, s->choice.c_str());
    out << line;
  }
  out << "gp band: errors inside +-2 sd (noise included), calibrated (model's own):";
  for (std::size_t a = 0; a < r.band_2sigma_fraction.size(); ++a) {
    std::snprintf(line, sizeof line, " %s %.1f %% (%.1f %%)", r.axis_names[a].c_str(),
                  100.0 * r.band_2sigma_fraction[a], 100.0 * r.band_2sigma_fraction_model[a]);
    out << line;
  }
  out << '\n';
  std::snprintf(line, sizeof line, "gp / best baseline (%s): %.3f; phase clock %s",
                r.best_baseline.c_str(), r.gp_to_best_baseline,
                r.state.phase_clock_enabled ? "on" : r.state.phase_clock_note.c_str());
  out << line;
  if (r.state.phase_clock_enabled) {
    std::snprintf(line, sizeof line,
                  " (reference %.3f s, last estimate %.3f s, %u intervals accepted, %u ignored)",
                  r.state.reference_period_s, r.state.final_period_estimate_s,
                  r.state.accepted_intervals, r.state.ignored_intervals);
    out << line;
  }
  std::snprintf(line, sizeof line, "; GP cycle (add + 31-point horizon, 6 axes): %.1f us mean\n",
                r.gp_cycle_us_mean);
  out << line;
  return out.str();
}

namespace {

// Mean and worst of one predictor's rmse_3d (or ratio) over the entries at one horizon.
struct Summary {
  double sum = 0.0, worst = 0.0;
  int count = 0;
  void add(double v) {
    sum += v;
    worst = std::max(worst, v);
    ++count;
  }
  double mean() const { return count > 0 ? sum / count : 0.0; }
};

// Band coverage over every trace and axis of horizon h: range and how many in 90-98 %.
std::string band_summary(const std::vector<BatchEntry>& entries, std::size_t h) {
  std::string out;
  for (const bool calibrated : {true, false}) {
    double lo = 1.0, hi = 0.0;
    int inside = 0, total = 0;
    for (const BatchEntry& e : entries) {
      const EvalResult& r = e.by_horizon[h];
      for (const double f : calibrated ? r.band_2sigma_fraction : r.band_2sigma_fraction_model) {
        lo = std::min(lo, f);
        hi = std::max(hi, f);
        inside += (f >= 0.90 && f <= 0.98) ? 1 : 0;
        ++total;
      }
    }
    char line[256];
    std::snprintf(line, sizeof line,
                  "gp band +-2 sd per trace and axis, %s: %.1f to %.1f %%, %d of %d in 90-98 %%\n",
                  calibrated ? "calibrated" : "model's own", 100.0 * lo, 100.0 * hi, inside, total);
    out += line;
  }
  return out;
}

}  // namespace

std::string batch_table(const std::vector<BatchEntry>& entries) {
  std::ostringstream out;
  if (entries.empty()) return "no traces\n";
  char line[512];
  const std::vector<EvalResult>& first = entries.front().by_horizon;
  for (std::size_t h = 0; h < first.size(); ++h) {
    std::snprintf(line, sizeof line,
                  "\n3D RMSE (mm), %.0f ms ahead, same scored samples for every predictor\n",
                  first[h].horizon_ms);
    out << line;
    std::snprintf(line, sizeof line, "%-36s", "trace");
    out << line;
    std::vector<std::string> names{"gp"};
    for (const PredictorScore& s : first[h].baselines) names.push_back(s.name);
    for (const std::string& n : names) {
      std::snprintf(line, sizeof line, " %8s", n.c_str());
      out << line;
    }
    out << "  gp/best  clock\n";
    std::vector<Summary> summaries(names.size());
    Summary ratio;
    for (const BatchEntry& e : entries) {
      const EvalResult& r = e.by_horizon[h];
      std::snprintf(line, sizeof line, "%-36.36s %8.4f", e.trace.c_str(), r.gp.rmse_3d);
      out << line;
      summaries[0].add(r.gp.rmse_3d);
      for (std::size_t b = 0; b < r.baselines.size() && b + 1 < names.size(); ++b) {
        std::snprintf(line, sizeof line, " %8.4f", r.baselines[b].rmse_3d);
        out << line;
        summaries[b + 1].add(r.baselines[b].rmse_3d);
      }
      ratio.add(r.gp_to_best_baseline);
      std::snprintf(line, sizeof line, "  %7.3f  %s\n", r.gp_to_best_baseline,
                    r.state.phase_clock_enabled ? "on" : "OFF (no period)");
      out << line;
    }
    for (const bool worst : {false, true}) {
      std::snprintf(line, sizeof line, "%-36s", worst ? "worst" : "mean");
      out << line;
      for (const Summary& s : summaries) {
        std::snprintf(line, sizeof line, " %8.4f", worst ? s.worst : s.mean());
        out << line;
      }
      std::snprintf(line, sizeof line, "  %7.3f\n", worst ? ratio.worst : ratio.mean());
      out << line;
    }
    double best_mean = 1e300;
    std::string best_name;
    for (std::size_t b = 1; b < names.size(); ++b) {
      if (summaries[b].mean() < best_mean) {
        best_mean = summaries[b].mean();
        best_name = names[b];
      }
    }
    std::snprintf(line, sizeof line,
                  "mean gp / mean of the best baseline (%s): %.3f; worst per-trace gp / best "
                  "baseline: %.3f\n",
                  best_name.c_str(), summaries[0].mean() / best_mean, ratio.worst);
    out << line;
    out << band_summary(entries, h);
  }
  return out.str();
}

nlohmann::json batch_json(const std::vector<BatchEntry>& entries) {
  nlohmann::json traces = nlohmann::json::array();
  for (const BatchEntry& e : entries) {
    nlohmann::json horizons = nlohmann::json::array();
    for (const EvalResult& r : e.by_horizon) horizons.push_back(to_json(r));
    traces.push_back({{"trace", e.trace}, {"horizons", horizons}});
  }
  nlohmann::json summary = nlohmann::json::array();
  if (!entries.empty()) {
    for (std::size_t h = 0; h < entries.front().by_horizon.size(); ++h) {
      std::map<std::string, Summary> per;
      Summary ratio;
      for (const BatchEntry& e : entries) {
        const EvalResult& r = e.by_horizon[h];
        per["gp"].add(r.gp.rmse_3d);
        for (const PredictorScore& s : r.baselines) per[s.name].add(s.rmse_3d);
        ratio.add(r.gp_to_best_baseline);
      }
      nlohmann::json p = nlohmann::json::object();
      double best_mean = 1e300;
      for (const auto& [name, s] : per) {
        p[name] = {{"mean_rmse_3d", s.mean()}, {"worst_rmse_3d", s.worst}};
        if (name != "gp") best_mean = std::min(best_mean, s.mean());
      }
      summary.push_back({{"horizon_ms", entries.front().by_horizon[h].horizon_ms},
                         {"predictors", p},
                         {"gp_mean_to_best_baseline_mean", per["gp"].mean() / best_mean},
                         {"gp_to_best_baseline_worst", ratio.worst},
                         {"gp_to_best_baseline_mean", ratio.mean()}});
    }
  }
  return {{"traces", traces}, {"summary", summary}};
}

}  // namespace needle::codegen
