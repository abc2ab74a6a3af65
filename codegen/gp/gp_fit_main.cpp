// gp_fit: fits the six GPs' hyperparameters on a tracking trace and writes the parameter file
// the firmware configuration is loaded from (+ a human-readable summary <out>.txt).
//   gp_fit --trace breathing.csv --out gp_params.json [--fit-s 60] [--spacing-ms 50]
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <fstream>
#include <string>

#include "codegen/gp/trace_fit.hpp"
#include "firmware/common/dimensions.hpp"

namespace {

using namespace needle::codegen;

// One fitted axis on stdout (hyperparameters, every start), its warnings on stderr; appends to
// not_usable why the axis must not be used. Returns true if it warned.
bool report_axis_fit(const Trace& trace, const TraceFit& fit, int a, std::string& not_usable) {
  const AxisFit& f = fit.axes[static_cast<std::size_t>(a)];
  if (!fit.parameters.fitted[static_cast<std::size_t>(a)]) {
    if (trace.has_angles || a < 3)
      not_usable += std::string(" ") + gp_axis_name(a) + " not fitted;";
    return false;
  }
  for (const std::string& w : f.warnings)
    not_usable += std::string(" ") + gp_axis_name(a) + ": " + w + ";";
  const auto& h = f.hyperparameters;
  std::printf(
      "%-7s LML %10.3f  c %9.4g  l %8.4g s  lp %7.4g  p %7.4f s  sn2 %9.4g  (%d segments, %d "
      "samples, "
      "period guess %.3f s)\n",
      gp_axis_name(a), f.lml, h.signal_variance, h.length_scale_s, h.periodic_length_scale,
      h.period_s, h.noise_variance, f.segments, f.samples, f.period_guess_s);
  for (const FitStart& s : f.starts) {
    std::printf("          start p %.3f l %.3g lp %.3g -> LML %10.3f%s%s\n", s.initial.period_s,
                s.initial.length_scale_s, s.initial.periodic_length_scale, s.lml,
                s.on_bound.empty() ? "" : " [on bound]",
                s.failure.empty() ? "" : " [line search stopped]");
  }
  bool warned = false;
  for (const std::string& w : f.warnings) {
    std::fprintf(stderr, "%s: %s\n", gp_axis_name(a), w.c_str());
    warned = true;
  }
  return warned;
}

// Fits, reports every axis, writes the parameter file and its summary with the verdict.
void fit_and_write(const std::string& trace_path, const std::string& out_path,
                   const TraceFitOptions& options) {
  const Trace trace = read_trace(trace_path);
  const TraceFit fit = fit_trace(trace, options);
  bool warned = false;
  std::string not_usable;  // the operator's verdict: why this fit must not be used
  for (int a = 0; a < needle::kGpOutputs; ++a)
    if (report_axis_fit(trace, fit, a, not_usable)) warned = true;
  GpParameterSet set = fit.parameters;
  set.source["trace"] = trace_path;
  write_gp_parameters(out_path, set);
  std::ofstream summary(out_path + ".txt");
  summary << gp_parameter_summary(set);
  std::printf("wrote %s and %s.txt%s\n", out_path.c_str(), out_path.c_str(),
              warned ? " (with warnings)" : "");
  const std::string verdict =
      not_usable.empty()
          ? "usable: every axis fitted without a warning"
          : "NOT usable:" + not_usable + " record again (longer, target visible) and refit";
  std::printf("verdict: %s\n", verdict.c_str());
  summary << "verdict: " << verdict << '\n';
}

}  // namespace

int main(int argc, char** argv) {
  std::string trace_path;
  std::string out_path;
  TraceFitOptions options;
  double spacing_ms = options.min_spacing_s * 1e3;
  CLI::App app{
      "Fit the GP hyperparameters (log marginal likelihood, L-BFGS-B, analytic gradients)"};
  app.add_option("--trace", trace_path,
                 "tracking trace (CSV: t_s,x_mm,y_mm,z_mm[,a_deg,b_deg,c_deg])")
      ->required();
  app.add_option("--out", out_path, "parameter file to write (JSON, checksummed)")->required();
  app.add_option("--fit-s", options.fit_s, "fit on the first S seconds")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e5));
  // Same minima as the parameter file reader (codegen/gp/gp_parameter_file.cpp): one control
  // period.
  app.add_option("--spacing-ms", spacing_ms, "window bin width (samples within it are averaged)")
      ->capture_default_str()
      ->check(CLI::Range(5.0, 10000.0));
  bool no_phase_clock = false;
  app.add_flag(
      "--no-phase-clock", no_phase_clock,
      "fit on tracker time (no breathing phase clock; see firmware/gp/breathing_phase_clock.hpp)");
  app.add_option("--window", options.window_samples, "window samples n_D")
      ->capture_default_str()
      ->check(CLI::Range(20, needle::kGpWindow));
  app.add_option("--starts", options.fit.starts, "optimiser start designs (1..6)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  options.phase_clock = !no_phase_clock;
  options.min_spacing_s = spacing_ms * 1e-3;
  try {
    fit_and_write(trace_path, out_path, options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gp_fit: %s\n", e.what());
    return 1;
  }
  return 0;
}
