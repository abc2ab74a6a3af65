#pragma once
// Synthetic respiratory motion of the target (Lujan et al. 1999):
//   z(t) = z0 - b(t) cos^(2n)(phi(t) - phi_axis),   d phi / dt = pi / tau(t)
// with slowly varying period tau(t) = tau (1 + e_tau(t)) and amplitude b(t) = b (1 + e_b(t)).
// e_* are stationary random processes with sd = the relative variation and time scale
// `variation_time_scale_s`: white noise smoothed by a Gaussian of that sd (the default, as the
// scikit-learn oracle script's generator, 10 s), or an Ornstein-Uhlenbeck process with that
// correlation time (rougher: at 8 s the period changes ~4 % from one breath to the next).
// Optional linear drift. Sampled like an optical tracker: nominal
// rate with time-stamp jitter (the stamps are the true measurement times), white noise, and
// random dropouts. Also writes the noise-free truth at every tick (dropped ones included).
#include <array>
#include <cstdint>

#include "codegen/trace/trace.hpp"

namespace needle::sim {

enum class VariationModel { kGaussianSmoothed, kOrnsteinUhlenbeck };

struct BreathingConfig {
  double duration_s = 180.0;
  double sample_rate_hz = 60.0;
  double timestamp_jitter_s = 0.001;  // uniform +- this around the nominal tick
  double dropout_probability = 0.03;
  double period_s = 4.0;              // tau
  int lujan_exponent_n = 2;           // cos^(2n)
  double period_variation = 0.05;     // relative sd of tau(t)
  double amplitude_variation = 0.05;  // relative sd of b(t)
  VariationModel variation_model = VariationModel::kGaussianSmoothed;
  double variation_time_scale_s = 10.0;
  std::array<double, 3> amplitude_mm{10.0, 10.0, 10.0};  // b per axis
  std::array<double, 3> offset_mm{0.0, 0.0, 0.0};        // z0 per axis
  std::array<double, 3> phase_rad{0.0, 0.25, 0.5};       // per-axis lag
  double drift_mm_per_min = 0.0;                         // on every position axis
  double noise_sd_mm = 0.1;
  bool with_angles = false;
  std::array<double, 3> base_abc_deg{30.0, 0.0, 180.0};  // needle pointing down: C at the wrap
  std::array<double, 3> angle_amplitude_deg{0.5, 0.3,
                                            0.8};  // added to A, B, C with the breathing shape
  double angle_noise_sd_deg = 0.01;
  std::uint64_t seed = 1;
};

struct BreathingTraces {
  codegen::Trace measured;  // what the tracker reports
  codegen::Trace truth;     // noise-free, every tick
};

// Throws std::invalid_argument on a configuration out of range.
BreathingTraces generate_breathing(const BreathingConfig& config);

}  // namespace needle::sim
