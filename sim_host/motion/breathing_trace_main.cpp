// breathing_trace: writes a synthetic breathing trace (and its noise-free truth) in the
// project's trace format. Example:
//   breathing_trace --out breathing.csv --truth breathing_truth.csv --duration-s 180 --seed 3
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "sim_host/motion/breathing_motion.hpp"

int main(int argc, char** argv) {
  needle::sim::BreathingConfig c;
  std::string out_path;
  std::string truth_path;
  CLI::App app{"Synthetic Lujan breathing trace (60 Hz tracker model)"};
  app.add_option("--out", out_path, "measured trace (CSV)")->required();
  app.add_option("--truth", truth_path, "noise-free trace at every tick (CSV)");
  app.add_option("--duration-s", c.duration_s, "length")->capture_default_str();
  app.add_option("--rate-hz", c.sample_rate_hz, "tracker rate")->capture_default_str();
  app.add_option("--jitter-s", c.timestamp_jitter_s, "time-stamp jitter (uniform +-)")
      ->capture_default_str();
  app.add_option("--dropout", c.dropout_probability, "dropout probability per sample")
      ->capture_default_str();
  app.add_option("--period-s", c.period_s, "breathing period tau")->capture_default_str();
  app.add_option("--lujan-n", c.lujan_exponent_n, "exponent n of cos^(2n)")->capture_default_str();
  app.add_option("--period-variation", c.period_variation, "relative sd of the period")
      ->capture_default_str();
  app.add_option("--amplitude-variation", c.amplitude_variation, "relative sd of the amplitude")
      ->capture_default_str();
  app.add_option("--variation-time-s", c.variation_time_scale_s, "time scale of the variations")
      ->capture_default_str();
  bool ornstein_uhlenbeck = false;
  app.add_flag("--ou-variation", ornstein_uhlenbeck,
               "Ornstein-Uhlenbeck variations (default: Gaussian-smoothed noise)");
  app.add_option("--amplitude-mm", c.amplitude_mm, "amplitude b of x, y, z (three values)");
  app.add_option("--phase-rad", c.phase_rad, "phase lag of x, y, z (three values)");
  app.add_option("--drift-mm-per-min", c.drift_mm_per_min, "linear drift")->capture_default_str();
  app.add_option("--noise-mm", c.noise_sd_mm, "tracker noise sd")->capture_default_str();
  app.add_flag("--angles", c.with_angles, "add a_deg, b_deg, c_deg columns");
  app.add_option("--seed", c.seed, "random seed")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (ornstein_uhlenbeck) c.variation_model = needle::sim::VariationModel::kOrnsteinUhlenbeck;
  try {
    const needle::sim::BreathingTraces traces = needle::sim::generate_breathing(c);
    needle::codegen::write_trace_file(traces.measured, out_path);
    if (!truth_path.empty()) needle::codegen::write_trace_file(traces.truth, truth_path);
    std::printf("wrote %zu samples (%zu ticks) to %s\n", traces.measured.size(),
                traces.truth.size(), out_path.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "breathing_trace: %s\n", e.what());
    return 1;
  }
  return 0;
}
