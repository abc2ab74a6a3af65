// gp_eval: scores the GP predictor against hold and linear extrapolation on a trace.
//   gp_eval --trace FILE --horizon-ms 150 [--params FILE] [--fit-s 60] [--truth FILE] [--json FILE]
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <fstream>

#include "codegen/gp/gp_evaluation.hpp"

int main(int argc, char** argv) {
  using namespace needle::codegen;
  std::string trace_path, params_path, truth_path, json_path;
  EvalOptions options;
  double spacing_ms = options.fit.min_spacing_s * 1e3;
  CLI::App app{"Causal evaluation of the GP predictor against last-value hold and linear extrapolation"};
  app.add_option("--trace", trace_path, "tracking trace (CSV)")->required();
  app.add_option("--horizon-ms", options.horizon_ms, "prediction horizon H")->required()->check(CLI::Range(1.0, 10000.0));
  app.add_option("--params", params_path, "GP parameter file (default: fit on the first --fit-s seconds)");
  app.add_option("--fit-s", options.fit.fit_s, "seconds fitted when no --params; scoring starts after")->capture_default_str();
  app.add_option("--spacing-ms", spacing_ms, "window bin width when fitting")->capture_default_str()->check(CLI::Range(5.0, 10000.0));
  bool no_phase_clock = false;
  app.add_flag("--no-phase-clock", no_phase_clock, "fit on tracker time (no breathing phase clock; see firmware/gp/breathing_phase_clock.hpp)");
  app.add_option("--truth", truth_path, "noise-free trace of the same motion: score against it");
  app.add_option("--json", json_path, "write the scores as JSON");
  CLI11_PARSE(app, argc, argv);
  options.fit.phase_clock = !no_phase_clock;
  options.fit.min_spacing_s = spacing_ms * 1e-3;
  try {
    const Trace trace = read_trace(trace_path);
    std::optional<Trace> truth;
    if (!truth_path.empty()) truth = read_trace(truth_path);
    if (!params_path.empty()) options.parameters = read_gp_parameters(params_path);
    const EvalResult result = evaluate(trace, truth ? &*truth : nullptr, options);
    if (result.fit) {
      const auto& clock = result.parameters.phase_clock;
      if (clock.reference_period_s > 0.0) {
        std::printf("fitted on %.0f s, in breathing phase time (reference period %.4f s, driven by %s):\n",
                    options.fit.fit_s, clock.reference_period_s, gp_axis_name(clock.reference_axis));
      } else {
        std::printf("fitted on %.0f s:\n", options.fit.fit_s);
      }
      for (int a = 0; a < needle::kGpOutputs; ++a) {
        if (!result.parameters.fitted[static_cast<std::size_t>(a)]) continue;
        const auto& h = result.parameters.axes[static_cast<std::size_t>(a)];
        std::printf("  %-7s c %9.4g l %8.4g lp %7.4g p %7.4f sn2 %9.4g LML %10.3f\n", gp_axis_name(a), h.signal_variance,
                    h.length_scale_s, h.periodic_length_scale, h.period_s, h.noise_variance,
                    result.parameters.lml[static_cast<std::size_t>(a)]);
        for (const std::string& w : result.fit->axes[static_cast<std::size_t>(a)].warnings)
          std::fprintf(stderr, "%s: %s\n", gp_axis_name(a), w.c_str());
      }
    }
    std::printf("%s", to_table(result).c_str());
    if (!json_path.empty()) {
      std::ofstream out(json_path);
      out << to_json(result).dump(2) << '\n';
      if (!out) throw std::runtime_error(json_path + ": write failed");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gp_eval: %s\n", e.what());
    return 1;
  }
  return 0;
}
