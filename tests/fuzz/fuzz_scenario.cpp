// Fuzz target: sim_host/sim's scenario reader on arbitrary text. A parse either throws
// ScenarioError naming the file, or returns a scenario whose every field lies in the range the
// reader documents (so the simulator never starts from a value it did not check).
#include <cmath>
#include <string>

#include "sim_host/sim/scenario.hpp"
#include "tests/fuzz/fuzz_check.hpp"
#include "tests/fuzz/fuzz_targets.hpp"

namespace needle::fuzz {
namespace {

constexpr const char* kSource = "fuzz.json";

bool in_range(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

void check_scenario(const sim::Scenario& s) {
  NEEDLE_FUZZ_CHECK(s.source == kSource);
  NEEDLE_FUZZ_CHECK(in_range(s.duration_s, 1.0, 1e5));
  NEEDLE_FUZZ_CHECK(s.sync_period_s == kSamplePeriod_s);  // any other period is refused
  NEEDLE_FUZZ_CHECK(in_range(s.plant.integration_step_s, 1e-5, 1e-3));
  NEEDLE_FUZZ_CHECK(s.plant.encoder_counts_per_rev >= 16 &&
                    s.plant.encoder_counts_per_rev <= (1u << 30));
  NEEDLE_FUZZ_CHECK(in_range(s.plant.torque_sensor_noise_sd_Nm, 0.0, 10.0));
  for (double q : s.initial_q_deg) NEEDLE_FUZZ_CHECK(in_range(q, -175.0, 175.0));
  (void)sim::parameters_of(s.parameter_set);

  for (int i = 0; i < 3; ++i) NEEDLE_FUZZ_CHECK(in_range(s.goal.position_m[i], -2.0, 2.0));
  const Eigen::Matrix3d& r = s.goal.rotation;
  NEEDLE_FUZZ_CHECK(r.allFinite());
  NEEDLE_FUZZ_CHECK((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9);
  NEEDLE_FUZZ_CHECK(std::fabs(r.determinant() - 1.0) < 1e-9);

  if (s.motion == sim::MotionSource::kTrace) {
    NEEDLE_FUZZ_CHECK(!s.trace_file.empty());
  } else {
    const sim::BreathingConfig& b = s.breathing;
    NEEDLE_FUZZ_CHECK(in_range(b.period_s, 0.5, 30.0));
    NEEDLE_FUZZ_CHECK(in_range(b.period_variation, 0.0, 0.3) &&
                      in_range(b.amplitude_variation, 0.0, 0.3));
    NEEDLE_FUZZ_CHECK(in_range(b.variation_time_scale_s, 0.1, 1e4));
    NEEDLE_FUZZ_CHECK(b.lujan_exponent_n >= 1 && b.lujan_exponent_n <= 5);
    for (int i = 0; i < 3; ++i) {
      NEEDLE_FUZZ_CHECK(in_range(b.amplitude_mm[static_cast<std::size_t>(i)], -50.0, 50.0));
      NEEDLE_FUZZ_CHECK(in_range(b.phase_rad[static_cast<std::size_t>(i)], -10.0, 10.0));
      NEEDLE_FUZZ_CHECK(in_range(b.angle_amplitude_deg[static_cast<std::size_t>(i)], -10.0, 10.0));
    }
    NEEDLE_FUZZ_CHECK(in_range(b.drift_mm_per_min, -10.0, 10.0));
  }

  const sim::TrackerMeasurementConfig& t = s.tracker;
  NEEDLE_FUZZ_CHECK(in_range(t.rate_hz, 1.0, 1000.0) && in_range(t.latency_s, 0.0, 1.0));
  NEEDLE_FUZZ_CHECK(in_range(t.noise_sd_m, 0.0, 10e-3) && in_range(t.angle_noise_sd_rad, 0.0, 0.1));
  NEEDLE_FUZZ_CHECK(in_range(t.dropout_probability, 0.0, 0.99) &&
                    in_range(t.fit_rms_m, 0.0, 2.5e-3));
  for (const sim::OcclusionWindow& w : t.occlusions) {
    NEEDLE_FUZZ_CHECK(in_range(w.start_s, 0.0, 1e6) && in_range(w.duration_s, 1e-3, 1e4));
  }

  for (const sim::FrameFault& f : s.frame_faults) {
    NEEDLE_FUZZ_CHECK(f.id <= 0x7FF && f.mask <= 0x7FF);
    NEEDLE_FUZZ_CHECK(in_range(f.probability, 0.0, 1.0) && in_range(f.start_s, 0.0, 1e6));
    NEEDLE_FUZZ_CHECK(!std::isnan(f.end_s) && f.end_s > f.start_s);
    NEEDLE_FUZZ_CHECK(f.max_count >= -1);
    if (f.action == sim::FaultAction::kDelay) NEEDLE_FUZZ_CHECK(in_range(f.delay_s, 1e-6, 10.0));
    if (f.action == sim::FaultAction::kCorrupt)
      NEEDLE_FUZZ_CHECK(f.corrupt_byte <= 7 && f.corrupt_xor != 0);
  }
  for (const sim::TimedFault& f : s.timed_faults) {
    NEEDLE_FUZZ_CHECK(in_range(f.at_s, 0.0, 1e6));
    NEEDLE_FUZZ_CHECK(f.node >= 1 && f.node <= 127);
    if (f.kind == sim::TimedFault::Kind::kDriveFault) NEEDLE_FUZZ_CHECK(f.node <= kJoints);
    NEEDLE_FUZZ_CHECK(f.until_s < 0.0 || f.until_s > f.at_s);
  }
  NEEDLE_FUZZ_CHECK(s.plant.seed == s.seed * 2 + 1 && s.tracker.seed == s.seed * 2 + 2 &&
                    s.breathing.seed == s.seed);
}

}  // namespace

int scenario(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  sim::Scenario parsed;
  try {
    parsed = sim::parse_scenario(text, kSource, "/nonexistent-fuzz-dir");
  } catch (const sim::ScenarioError& e) {
    // Any other exception type escapes and counts as a crash: bad input is a ScenarioError.
    NEEDLE_FUZZ_CHECK(std::string(e.what()).rfind(std::string(kSource) + ": ", 0) == 0);
    return 0;
  }
  check_scenario(parsed);
  return 0;
}

}  // namespace needle::fuzz
