// gp_eval: scores the controller's predictor against hold, linear extrapolation, a Kalman filter
// and least-squares autoregressions on the same samples (codegen/gp/gp_evaluation.hpp).
//   gp_eval --trace FILE --horizon-ms 150 [--horizon-ms 300] [--params FILE] [--fit-s 60] [--truth
//   FILE] [--json FILE] gp_eval --trace-dir DIR --horizon-ms 150 --horizon-ms 300 [--json FILE]
//   (batch: one table)
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>

#include "codegen/gp/gp_evaluation.hpp"

namespace {
using namespace needle::codegen;

void print_fit(const EvalResult& result, double fit_s) {
  if (!result.fit) return;
  const auto& clock = result.parameters.phase_clock;
  if (clock.reference_period_s > 0.0) {
    std::printf(
        "fitted on %.0f s, in breathing phase time (reference period %.4f s, driven by %s):\n",
        fit_s, clock.reference_period_s, gp_axis_name(clock.reference_axis));
  } else {
    std::printf("fitted on %.0f s (phase clock %s):\n", fit_s,
                result.state.phase_clock_note.c_str());
  }
  for (int a = 0; a < needle::kGpOutputs; ++a) {
    if (!result.parameters.fitted[static_cast<std::size_t>(a)]) continue;
    const auto& h = result.parameters.axes[static_cast<std::size_t>(a)];
    std::printf("  %-7s c %9.4g l %8.4g lp %7.4g p %7.4f sn2 %9.4g LML %10.3f\n", gp_axis_name(a),
                h.signal_variance, h.length_scale_s, h.periodic_length_scale, h.period_s,
                h.noise_variance, result.parameters.lml[static_cast<std::size_t>(a)]);
  }
  for (const std::string& w : result.state.fit_warnings) std::fprintf(stderr, "%s\n", w.c_str());
}

// Every horizon on one trace; the fit is done once and reused.
BatchEntry evaluate_horizons(const std::string& path, const std::vector<double>& horizons_ms,
                             EvalOptions options, const std::optional<Trace>& truth) {
  const Trace trace = read_trace(path);
  BatchEntry entry;
  entry.trace = std::filesystem::path(path).filename().string();
  for (double h : horizons_ms) {
    options.horizon_ms = h;
    entry.by_horizon.push_back(evaluate(trace, truth ? &*truth : nullptr, options));
    if (!options.parameters && !options.fitted) options.fitted = entry.by_horizon.back().fit;
  }
  return entry;
}

void write_json(const std::string& path, const nlohmann::json& j) {
  std::ofstream out(path);
  out << j.dump(2) << '\n';
  if (!out) throw std::runtime_error(path + ": write failed");
}

// Per scored sample: horizon, time, axis, gp error, its band's sd (calibrated; reliability
// plots), each baseline's error, the model's own sd.
void write_band_csv(const std::string& path, const std::vector<BatchEntry>& entries) {
  std::ofstream out(path);
  out << "trace,horizon_ms,t_s,axis,error,sd";
  if (!entries.empty() && !entries.front().by_horizon.empty())
    for (const PredictorScore& b : entries.front().by_horizon.front().baselines)
      out << ",error_" << b.name;
  out << ",sd_model\n";
  for (const BatchEntry& e : entries)
    for (const EvalResult& r : e.by_horizon)
      for (std::size_t i = 0; i < r.gp_errors.size(); ++i)
        for (std::size_t a = 0; a < r.gp_errors[i].size(); ++a) {
          out << e.trace << ',' << r.horizon_ms << ',' << r.scored_t_s[i] << ',' << r.axis_names[a]
              << ',' << r.gp_errors[i][a] << ',' << r.gp_sd[i][a];
          for (std::size_t b = 0; b < r.baselines.size(); ++b)
            out << ',' << r.baseline_errors[i][b * r.gp_errors[i].size() + a];
          out << ',' << r.gp_sd_model[i][a] << '\n';
        }
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace

int main(int argc, char** argv) {
  std::string trace_path, trace_dir, params_path, truth_path, json_path, band_csv_path;
  std::vector<double> horizons_ms;
  EvalOptions options;
  double spacing_ms = options.fit.min_spacing_s * 1e3;
  CLI::App app{
      "Causal evaluation of the controller's predictor against simple predictors tuned on the fit "
      "interval"};
  auto* trace_option = app.add_option("--trace", trace_path, "tracking trace (CSV)");
  auto* dir_option =
      app.add_option("--trace-dir", trace_dir, "batch: every *.csv in this folder, one table");
  trace_option->excludes(dir_option);
  app.add_option("--horizon-ms", horizons_ms, "prediction horizon H (repeat for several)")
      ->required()
      ->check(CLI::Range(1.0, 10000.0));
  app.add_option("--params", params_path,
                 "GP parameter file (default: fit on the first --fit-s seconds)");
  app.add_option("--fit-s", options.fit.fit_s,
                 "seconds fitted (and tuning the baselines); scoring starts after")
      ->capture_default_str();
  app.add_option("--spacing-ms", spacing_ms, "window bin width when fitting")
      ->capture_default_str()
      ->check(CLI::Range(5.0, 10000.0));
  bool no_phase_clock = false;
  app.add_flag(
      "--no-phase-clock", no_phase_clock,
      "fit on tracker time (no breathing phase clock; see firmware/gp/breathing_phase_clock.hpp)");
  app.add_flag("--gp-only", options.gp_only,
               "score the six GPs alone, without the autoregressions they are stacked with");
  app.add_option("--truth", truth_path, "noise-free trace of the same motion: score against it");
  app.add_option("--json", json_path, "write the scores as JSON");
  app.add_option(
      "--band-csv", band_csv_path,
      "write every scored error, its band's sd (calibrated, as the controller shows it) and "
      "the model's own sd (sd_model) for reliability plots");
  CLI11_PARSE(app, argc, argv);
  if (trace_path.empty() == trace_dir.empty()) {
    std::fprintf(stderr, "gp_eval: give --trace FILE or --trace-dir DIR\n");
    return 2;
  }
  options.fit.phase_clock = !no_phase_clock;
  options.fit.min_spacing_s = spacing_ms * 1e-3;
  try {
    std::optional<Trace> truth;
    if (!truth_path.empty()) truth = read_trace(truth_path);
    if (!params_path.empty()) options.parameters = read_gp_parameters(params_path);
    std::vector<BatchEntry> entries;
    if (!trace_path.empty()) {
      entries.push_back(evaluate_horizons(trace_path, horizons_ms, options, truth));
      print_fit(entries.front().by_horizon.front(), options.fit.fit_s);
      for (const EvalResult& r : entries.front().by_horizon) std::printf("%s", to_table(r).c_str());
      if (!json_path.empty()) {
        const auto& by = entries.front().by_horizon;
        write_json(json_path, by.size() == 1 ? to_json(by.front()) : batch_json(entries));
      }
    } else {
      std::vector<std::string> paths;
      for (const auto& f : std::filesystem::directory_iterator(trace_dir))
        if (f.path().extension() == ".csv") paths.push_back(f.path().string());
      std::sort(paths.begin(), paths.end());
      if (paths.empty()) throw std::invalid_argument(trace_dir + ": no *.csv traces");
      for (const std::string& p : paths) {
        std::fprintf(stderr, "%s\n", p.c_str());
        entries.push_back(evaluate_horizons(p, horizons_ms, options, truth));
      }
      std::printf("%s", batch_table(entries).c_str());
      if (!json_path.empty()) write_json(json_path, batch_json(entries));
    }
    if (!band_csv_path.empty()) write_band_csv(band_csv_path, entries);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gp_eval: %s\n", e.what());
    return 1;
  }
  return 0;
}
