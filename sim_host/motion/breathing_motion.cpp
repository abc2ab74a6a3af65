#include "sim_host/motion/breathing_motion.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace needle::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A stationary zero-mean process with sd `sd`, evaluated at increasing times.
class SlowVariation {
 public:
  SlowVariation(VariationModel model, double sd, double time_scale_s, double duration_s,
                std::mt19937_64& rng)
      : model_(model), sd_(sd), time_scale_s_(time_scale_s), rng_(rng) {
    if (model_ == VariationModel::kOrnsteinUhlenbeck) {
      value_ = sd_ * normal_(rng_);
      return;
    }
    // White noise on a grid, smoothed by a unit-energy Gaussian of sd time_scale_s.
    const int half = static_cast<int>(std::ceil(3.0 * time_scale_s_ / kGrid_s));
    std::vector<double> kernel(static_cast<std::size_t>(2 * half + 1));
    double energy = 0.0;
    for (int i = -half; i <= half; ++i) {
      const double x = i * kGrid_s / time_scale_s_;
      kernel[static_cast<std::size_t>(i + half)] = std::exp(-0.5 * x * x);
      energy += std::exp(-x * x);
    }
    const int points = static_cast<int>(std::ceil(duration_s / kGrid_s)) + 2;
    std::vector<double> white(static_cast<std::size_t>(points + 2 * half));
    for (double& w : white) w = normal_(rng_);
    grid_.resize(static_cast<std::size_t>(points));
    for (int j = 0; j < points; ++j) {
      double sum = 0.0;
      for (int i = 0; i <= 2 * half; ++i)
        sum += kernel[static_cast<std::size_t>(i)] * white[static_cast<std::size_t>(j + i)];
      grid_[static_cast<std::size_t>(j)] = sd_ * sum / std::sqrt(energy);
    }
    value_ = grid_[0];
  }
  // Value at t, which must not decrease between calls; dt = t - previous t.
  double advance(double t, double dt) {
    if (model_ == VariationModel::kOrnsteinUhlenbeck) {
      const double decay = std::exp(-dt / time_scale_s_);
      value_ = value_ * decay + sd_ * std::sqrt(1.0 - decay * decay) * normal_(rng_);
      return value_;
    }
    const double x = std::max(t, 0.0) / kGrid_s;
    const auto j = std::min(static_cast<std::size_t>(x), grid_.size() - 2);
    const double f = x - static_cast<double>(j);
    value_ = grid_[j] + f * (grid_[j + 1] - grid_[j]);
    return value_;
  }
  double value() const { return value_; }

 private:
  static constexpr double kGrid_s = 0.05;
  VariationModel model_;
  double sd_;
  double time_scale_s_;
  std::mt19937_64& rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::vector<double> grid_;
  double value_ = 0.0;
};

double wrap_deg(double angle) {
  double a = std::fmod(angle + 180.0, 360.0);
  if (a <= 0.0) a += 360.0;
  return a - 180.0;  // (-180, 180]
}

void check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("breathing config: " + what);
}

// Throws std::invalid_argument naming the first field out of its range.
void validate_config(const BreathingConfig& c) {
  check(c.duration_s > 0.0 && c.duration_s <= 1e6, "duration_s must be in (0, 1e6]");
  check(c.sample_rate_hz >= 1.0 && c.sample_rate_hz <= 10000.0,
        "sample_rate_hz must be in [1, 10000]");
  check(c.timestamp_jitter_s >= 0.0 && c.timestamp_jitter_s < 0.45 / c.sample_rate_hz,
        "timestamp_jitter_s must be >= 0 and below 0.45 sample periods");
  check(c.dropout_probability >= 0.0 && c.dropout_probability < 1.0,
        "dropout_probability must be in [0, 1)");
  check(c.period_s >= 0.5 && c.period_s <= 30.0, "period_s must be in [0.5, 30]");
  check(c.lujan_exponent_n >= 1 && c.lujan_exponent_n <= 5, "lujan_exponent_n must be in [1, 5]");
  check(c.period_variation >= 0.0 && c.period_variation <= 0.3,
        "period_variation must be in [0, 0.3]");
  check(c.amplitude_variation >= 0.0 && c.amplitude_variation <= 0.3,
        "amplitude_variation must be in [0, 0.3]");
  check(c.variation_time_scale_s > 0.0 && c.variation_time_scale_s <= 1e4,
        "variation_time_scale_s must be in (0, 1e4]");
  check(c.noise_sd_mm >= 0.0 && c.angle_noise_sd_deg >= 0.0, "noise sd must be >= 0");
}

// The comment lines of both traces: the model, its variation and the measurement's imperfections.
void describe_traces(const BreathingConfig& c, BreathingTraces& out) {
  for (codegen::Trace* t : {&out.measured, &out.truth}) {
    t->has_angles = c.with_angles;
    t->comments.push_back(
        "synthetic Lujan breathing: tau " + std::to_string(c.period_s) + " s, n " +
        std::to_string(c.lujan_exponent_n) + ", period/amplitude variation " +
        std::to_string(c.period_variation) + "/" + std::to_string(c.amplitude_variation) + " (" +
        (c.variation_model == VariationModel::kGaussianSmoothed ? "gaussian-smoothed"
                                                                : "ornstein-uhlenbeck") +
        ", " + std::to_string(c.variation_time_scale_s) + " s), seed " + std::to_string(c.seed));
  }
  out.measured.comments.push_back("measured: noise sd " + std::to_string(c.noise_sd_mm) +
                                  " mm, dropouts " + std::to_string(c.dropout_probability) + ", " +
                                  std::to_string(c.sample_rate_hz) + " Hz, jitter +-" +
                                  std::to_string(c.timestamp_jitter_s) + " s");
  out.truth.comments.push_back("truth: noise-free, every tick");
}

}  // namespace

BreathingTraces generate_breathing(const BreathingConfig& c) {
  validate_config(c);
  std::mt19937_64 rng(c.seed);
  std::uniform_real_distribution<double> jitter(-c.timestamp_jitter_s, c.timestamp_jitter_s);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  SlowVariation period_error(c.variation_model, c.period_variation, c.variation_time_scale_s,
                             c.duration_s + 1.0, rng);
  SlowVariation amplitude_error(c.variation_model, c.amplitude_variation, c.variation_time_scale_s,
                                c.duration_s + 1.0, rng);

  BreathingTraces out;
  describe_traces(c, out);

  const long ticks = static_cast<long>(std::floor(c.duration_s * c.sample_rate_hz)) + 1;
  double phase = 0.0;
  double previous_t = 0.0;
  double previous_rate = kPi / (c.period_s * (1.0 + period_error.value()));
  for (long k = 0; k < ticks; ++k) {
    const double t = k / c.sample_rate_hz + (k == 0 ? 0.0 : jitter(rng));
    const double dt = t - previous_t;
    if (k > 0) {
      const double rate = kPi / (c.period_s * (1.0 + period_error.advance(t, dt)));
      amplitude_error.advance(t, dt);
      phase += 0.5 * (rate + previous_rate) * dt;  // trapezoid: the rate varies slowly
      previous_rate = rate;
    }
    previous_t = t;
    const double amplitude_scale = 1.0 + amplitude_error.value();
    std::array<double, 3> position{};
    std::array<double, 3> shape{};
    for (std::size_t a = 0; a < 3; ++a) {
      shape[a] = std::pow(std::cos(phase - c.phase_rad[a]), 2 * c.lujan_exponent_n);
      position[a] = c.offset_mm[a] - c.amplitude_mm[a] * amplitude_scale * shape[a] +
                    c.drift_mm_per_min / 60.0 * t;
    }
    std::array<double, 3> abc{};
    for (std::size_t a = 0; a < 3; ++a)
      abc[a] = c.base_abc_deg[a] + c.angle_amplitude_deg[a] * amplitude_scale * shape[0];

    out.truth.t_s.push_back(t);
    out.truth.position_mm.push_back(position);
    if (c.with_angles) {
      std::array<double, 3> wrapped{};
      for (std::size_t a = 0; a < 3; ++a) wrapped[a] = wrap_deg(abc[a]);
      out.truth.abc_deg.push_back(wrapped);
    }
    if (unit(rng) < c.dropout_probability) continue;
    std::array<double, 3> measured_position{};
    for (std::size_t a = 0; a < 3; ++a)
      measured_position[a] = position[a] + c.noise_sd_mm * normal(rng);
    out.measured.t_s.push_back(t);
    out.measured.position_mm.push_back(measured_position);
    if (c.with_angles) {
      std::array<double, 3> measured_abc{};
      for (std::size_t a = 0; a < 3; ++a)
        measured_abc[a] = wrap_deg(abc[a] + c.angle_noise_sd_deg * normal(rng));
      out.measured.abc_deg.push_back(measured_abc);
    }
  }
  return out;
}

}  // namespace needle::sim
