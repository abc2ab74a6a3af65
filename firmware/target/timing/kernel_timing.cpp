#include "firmware/target/timing/kernel_timing.hpp"

#include <cmath>
#include <cstdint>

#include "firmware/gp/motion_predictor.hpp"
#include "firmware/mpc/generated/mpc_constants.hpp"
#include "firmware/mpc/tracking_mpc.hpp"

namespace needle::timing {
namespace {

constexpr double kTs_s = 0.005;
constexpr int kMpcSteps = 400;
constexpr int kGpMeasuredCycles = 400;
constexpr double kTrackerPeriod_s = 1.0 / 60.0;
constexpr double kBreathPeriod_s = 4.15;
constexpr double kPi = 3.14159265358979323846;

// Static storage: the solver and the six GP windows (~1.2 MB) never sit on a stack.
mpc::TrackingMpc g_mpc;
gp::MotionPredictor g_predictor;
gp::HorizonPrediction g_prediction;

// Deterministic noise in [-0.5, 0.5) (the same numbers on every target).
double uniform_noise(std::uint32_t& state) {
  state = state * 1664525u + 1013904223u;
  return static_cast<double>(state >> 8) / 16777216.0 - 0.5;
}

}  // namespace

KernelTimingResult run_mpc_timing(RegionMeter& meter) {
  KernelTimingResult result;
  g_mpc.reset();
  mpc::JointState x = mpc::JointState::Zero();
  mpc::ReferenceStates xr = mpc::ReferenceStates::Zero();
  const mpc::ReferenceInputs ur = mpc::ReferenceInputs::Zero();
  for (int step = 0; step < kMpcSteps; ++step) {
    for (int j = 0; j < kJoints; ++j) {
      const double target = step < kMpcSteps / 2 ? 1.0 : mpc::generated::kPositionLimit_rad[j] + 0.1;
      xr.col(j).setConstant(target);  // velocity references stay 0
    }
    meter.begin();
    const mpc::MpcStep out = g_mpc.step(x, xr, ur);
    meter.end();
    ++result.regions;
    // Softened solves (the joint cannot brake within its limit from x_0: finite horizon, no
    // terminal set) are certified on the widened limits; a cap or invalid input is a failure.
    if (out.status != mpc::SolveStatus::kConverged && out.status != mpc::SolveStatus::kStateConstraintsSoftened)
      ++result.failures;
    for (int j = 0; j < kJoints; ++j) {
      x(j) += kTs_s * x(kJoints + j) + 0.5 * kTs_s * kTs_s * out.input(j);
      x(kJoints + j) += kTs_s * out.input(j);
    }
  }
  return result;
}

KernelTimingResult run_gp_timing(RegionMeter& meter) {
  KernelTimingResult result;
  gp::MotionPredictorConfig config;
  for (int i = 0; i < kGpOutputs; ++i) {
    const bool position = i < 3;  // mm; the angles in deg
    config.axes[static_cast<std::size_t>(i)] = gp::QuasiPeriodicHyperparameters{
        position ? 10.0 : 0.05, 7.5, 2.0, kBreathPeriod_s, position ? 0.01 : 1e-4};
  }
  config.goal.position_mm = Eigen::Vector3d(500.0, 0.0, 300.0);
  config.goal.abc_deg = Eigen::Vector3d(0.0, 0.0, 180.0);
  if (!g_predictor.configure(config).ok()) {
    result.failures = 1;
    return result;
  }
  std::uint32_t noise = 12345u;
  double next_sample_s = 0.0;
  const double fill_s = config.window_samples * config.min_spacing_s + 1.0;
  const int cycles = static_cast<int>(fill_s / kTs_s) + kGpMeasuredCycles;
  for (int cycle = 0; cycle < cycles; ++cycle) {
    const double now_s = cycle * kTs_s;
    const bool measured = cycle >= cycles - kGpMeasuredCycles;
    if (measured) meter.begin();
    if (now_s >= next_sample_s) {
      const double phase = 2.0 * kPi * next_sample_s / kBreathPeriod_s;
      gp::TrackerSample s;
      s.t_s = next_sample_s;
      s.position_mm = config.goal.position_mm +
                      Eigen::Vector3d(5.0 * std::sin(phase), 1.0 * std::sin(phase + 0.5), 2.0 * std::cos(phase)) +
                      Eigen::Vector3d(uniform_noise(noise), uniform_noise(noise), uniform_noise(noise)) * 0.2;
      s.abc_deg = config.goal.abc_deg + Eigen::Vector3d(0.1 * std::sin(phase), 0.3 * std::cos(phase), 0.05);
      s.valid = true;
      if (g_predictor.add_sample(s) != gp::SampleVerdict::kAccepted) ++result.failures;
      next_sample_s += kTrackerPeriod_s;
    }
    if (measured) {
      g_predictor.predict_horizon(now_s, g_prediction, gp::variance_at(kHorizonSteps));
      meter.end();
      ++result.regions;
      if (!g_prediction.mean.allFinite() || !std::isfinite(g_prediction.latent_variance(0, kHorizonSteps)))
        ++result.failures;
    }
  }
  return result;
}

}  // namespace needle::timing
