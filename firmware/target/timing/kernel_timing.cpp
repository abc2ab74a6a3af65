#include "firmware/target/timing/kernel_timing.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "firmware/clik/path_window.hpp"
#include "firmware/common/dimensions.hpp"
#include "firmware/control/controller.hpp"
#include "firmware/gp/motion_predictor.hpp"
#include "firmware/gp/pose_coordinates.hpp"
#include "firmware/mpc/generated/mpc_constants.hpp"
#include "firmware/mpc/tracking_mpc.hpp"
#include "firmware/robot/kinematics.hpp"

namespace needle::timing {
namespace {

constexpr double kTs_s = kSamplePeriod_s;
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
      const double target =
          step < kMpcSteps / 2 ? 1.0 : mpc::generated::kPositionLimit_rad[j] + 0.1;
      xr.col(j).setConstant(target);  // velocity references stay 0
    }
    meter.begin();
    const mpc::MpcStep out = g_mpc.step(x, xr, ur);
    meter.end();
    ++result.regions;
    // From rest the terminal braking rows keep every QP admissible (firmware/mpc/README.md):
    // a softened solve, a cap or invalid input is a failure.
    if (out.status != mpc::SolveStatus::kConverged) ++result.failures;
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
  config.deferred_work = true;           // as the controller runs it: one deferred job per cycle
  config.autoregression.enabled = true;  // the product's predictor (codegen predictor_config)
  if (!g_predictor.configure(config).ok()) {
    result.failures = 1;
    return result;
  }
  std::uint32_t noise = 12345u;
  double next_sample_s = 0.0;
  // The window's fill, then the stack's first kMinScoredRecords scored records (~1.2 s).
  const double fill_s = config.window_samples * config.min_spacing_s + 3.0;
  const int cycles = static_cast<int>(fill_s / kTs_s) + kGpMeasuredCycles;
  for (int cycle = 0; cycle < cycles; ++cycle) {
    const double now_s = cycle * kTs_s;
    const bool measured = cycle >= cycles - kGpMeasuredCycles;
    if (measured) meter.begin();
    const bool sample_due = now_s >= next_sample_s;
    if (sample_due) {
      const double phase = 2.0 * kPi * next_sample_s / kBreathPeriod_s;
      gp::TrackerSample s;
      s.t_s = next_sample_s;
      s.position_mm =
          config.goal.position_mm +
          Eigen::Vector3d(5.0 * std::sin(phase), 1.0 * std::sin(phase + 0.5),
                          2.0 * std::cos(phase)) +
          Eigen::Vector3d(uniform_noise(noise), uniform_noise(noise), uniform_noise(noise)) * 0.2;
      s.abc_deg =
          config.goal.abc_deg + Eigen::Vector3d(0.1 * std::sin(phase), 0.3 * std::cos(phase), 0.05);
      s.valid = true;
      if (g_predictor.add_sample(s) != gp::SampleVerdict::kAccepted) ++result.failures;
      next_sample_s += kTrackerPeriod_s;
    }
    g_predictor.deferred_step(sample_due);  // as Controller::step() calls it
    if (measured) {
      g_predictor.predict_horizon(now_s, g_prediction, gp::variance_at(kHorizonSteps));
      meter.end();
      ++result.regions;
      if (!g_prediction.mean.allFinite() ||
          !std::isfinite(g_prediction.latent_variance(0, kHorizonSteps)) ||
          !g_predictor.autoregression_ready() || !(g_predictor.stack_weights()(0, 0) < 1.0))
        ++result.failures;  // measured with the stack in use
    }
  }
  return result;
}

}  // namespace needle::timing

namespace needle::timing {
namespace {

constexpr int kControllerWarmUpCycles = 3200;  // 16 s: 200 bins of 50 ms, the stack, the blend-in
constexpr int kControllerMeasuredCycles = 800;
constexpr std::size_t kHoldPathSamples = 64;

control::Controller g_controller;
std::array<clik::PathSample, kHoldPathSamples> g_hold_path;

// The plant follows the commanded accelerations exactly (the MPC's own model); the tracker sees
// the goal pose plus a breathing displacement.
class HoldIo final : public control::ControllerIo {
 public:
  HoldIo(const robot::JointVector& q0_rad, const gp::TrackedPose& goal)
      : q_rad_(q0_rad), goal_(goal) {}

  // One cycle of actuation delay, as on the bus and as the controller is configured by default
  // (ControllerConfig::actuation_delay_cycles = 1): the command computed in cycle k acts from
  // cycle k + 1 on. (Applied at once, the plant contradicted the controller's model of its own
  // command, and the loop settled into a limit cycle with u_0 at the acceleration bound.)
  void advance(double now_s, const robot::JointVector& latest_qdd_rad_s2) {
    q_rad_ += kTs_s * qd_rad_s_ + 0.5 * kTs_s * kTs_s * acting_qdd_rad_s2_;
    qd_rad_s_ += kTs_s * acting_qdd_rad_s2_;
    acting_qdd_rad_s2_ = latest_qdd_rad_s2;
    now_s_ = now_s;
  }
  bool read_joints(control::JointMeasurements& out) override {
    out.q_rad = q_rad_;
    out.qd_rad_s = qd_rad_s_;
    out.torque_Nm.setZero();
    out.complete = true;
    out.drives_enabled = true;
    return true;
  }
  bool next_tracker_sample(control::TrackerMeasurement& out) override {
    if (next_sample_s_ > now_s_) return false;
    const double phase = 2.0 * kPi * next_sample_s_ / kBreathPeriod_s;
    const Eigen::Vector3d breathing_mm(1.0 * std::sin(phase + 0.5), 0.5 * std::sin(phase),
                                       3.0 * std::sin(phase));
    const Eigen::Vector3d noise_mm(uniform_noise(noise_), uniform_noise(noise_),
                                   uniform_noise(noise_));
    out.t_s = next_sample_s_;
    out.position_m = (goal_.position_mm + breathing_mm + 0.2 * noise_mm) * 1e-3;
    out.rotation = gp::rotation_from_abc_deg(goal_.abc_deg);
    out.valid = true;
    next_sample_s_ += kTrackerPeriod_s;
    return true;
  }
  control::BusHealth health() override { return control::BusHealth{}; }
  void write(const control::TorqueCommand& command) override { enabled_ = command.enable; }
  bool enabled() const { return enabled_; }
  const robot::JointVector& q_rad() const { return q_rad_; }

 private:
  robot::JointVector q_rad_;
  robot::JointVector qd_rad_s_ = robot::JointVector::Zero();
  robot::JointVector acting_qdd_rad_s2_ = robot::JointVector::Zero();
  gp::TrackedPose goal_;
  double now_s_ = 0.0, next_sample_s_ = 0.0;
  std::uint32_t noise_ = 777u;
  bool enabled_ = false;
};

// Holding against millimetres of breathing takes a small fraction of the acceleration limits; a
// command near them is a limit cycle (as with the plant's actuation timing off by a cycle).
bool holds_quietly(const robot::JointVector& qdd_rad_s2) {
  for (int j = 0; j < kJoints; ++j) {
    if (!(std::fabs(qdd_rad_s2(j)) < 0.5 * mpc::generated::kAccelerationLimit_rad_per_s2[j]))
      return false;
  }
  return true;
}

}  // namespace

namespace {

// The whole step's two workloads: holding a pose, or holding it with every joint pressed against
// a position limit; each has its own per-cycle checks (run_controller_workload).
enum class ControllerWorkload { kHold, kAtLimits };

// Largest amount by which a plant joint is beyond its position limit (0 inside).
double limit_excess_rad(const robot::JointVector& q_rad) {
  double excess = 0.0;
  for (int j = 0; j < kJoints; ++j)
    excess = std::max(excess, std::fabs(q_rad(j)) - mpc::generated::kPositionLimit_rad[j]);
  return excess;
}

KernelTimingResult run_controller_workload(RegionMeter& meter, const robot::JointVector& q0_rad,
                                           ControllerWorkload workload) {
  KernelTimingResult result;
  const robot::Pose flange_to_tool{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.15)};
  const robot::Pose tip = robot::tool_pose(q0_rad, flange_to_tool);
  // The planned path holds the tip on the goal: approach, insertion and dwell all at q0.
  g_hold_path.fill(clik::held_path_sample(q0_rad, flange_to_tool));
  control::ControllerConfig config;
  config.path = g_hold_path.data();
  config.path_samples = g_hold_path.size();
  config.insertion_start_index = 8;
  config.insertion_end_index = 40;
  config.clik.goal_position_m = tip.position_m;
  config.clik.flange_to_tool = flange_to_tool;
  for (int i = 0; i < kGpOutputs; ++i) {
    const bool position = i < 3;
    config.predictor.axes[static_cast<std::size_t>(i)] = gp::QuasiPeriodicHyperparameters{
        position ? 10.0 : 0.05, 7.5, 2.0, kBreathPeriod_s, position ? 0.01 : 1e-4};
  }
  config.predictor.goal.position_mm = tip.position_m * 1e3;
  config.predictor.goal.abc_deg = gp::abc_deg_from_rotation(tip.rotation);
  config.predictor.autoregression.enabled = true;  // the product's predictor
  config.tracker_latency_s = 0.0;
  if (g_controller.configure(config) != control::ConfigError::kNone) {
    result.failures = 1;
    return result;
  }
  HoldIo io(q0_rad, config.predictor.goal);
  int constrained_cycles = 0;
  int locked_cycles = 0;
  for (int cycle = 0; cycle < kControllerWarmUpCycles + kControllerMeasuredCycles; ++cycle) {
    const double now_s = cycle * kTs_s;
    io.advance(now_s, g_controller.telemetry().qdd_command_rad_s2);
    const bool measured = cycle >= kControllerWarmUpCycles;
    if (measured) meter.begin();
    g_controller.step(now_s, io);
    if (!measured) continue;
    meter.end();
    ++result.regions;
    const control::Telemetry& tel = g_controller.telemetry();
    const gp::MotionPredictor& predictor = g_controller.predictor();
    bool ok = io.enabled() && tel.follow_prediction &&
              tel.mpc_status == mpc::SolveStatus::kConverged && predictor.autoregression_ready() &&
              predictor.stack_weights()(0, 0) < 1.0;
    if (workload == ControllerWorkload::kHold) ok = ok && holds_quietly(tel.qdd_command_rad_s2);
    if (workload == ControllerWorkload::kAtLimits)
      ok = ok && limit_excess_rad(io.q_rad()) <= robot::kStateCheckSlack;
    if (tel.mpc_iterations > 0) ++constrained_cycles;
    if (tel.clik_locked_joints > 0) ++locked_cycles;
    if (!ok) ++result.failures;
  }
  // Pressed against the limits, the references must have held joints at their limits in a good
  // share of the cycles, or the workload measured the hold again.
  if (workload == ControllerWorkload::kAtLimits && 4 * locked_cycles < result.regions)
    ++result.failures;
  result.constrained = constrained_cycles;
  result.locked = locked_cycles;
  return result;
}

}  // namespace

KernelTimingResult run_controller_timing(RegionMeter& meter) {
  robot::JointVector q0_rad;
  q0_rad << 0.0, 0.6, 0.0, -1.3, 0.0, 1.2, 0.0;  // needle down in front of the robot
  return run_controller_workload(meter, q0_rad, ControllerWorkload::kHold);
}

KernelTimingResult run_controller_limits_timing(RegionMeter& meter) {
  // Every joint kLimitMargin_rad inside a position limit, alternating sides; A2, A4 and A6 far
  // from 0, so no singularity. The breathing moves the joints by more than the margin.
  constexpr double kLimitMargin_rad = 0.002;
  robot::JointVector q0_rad;
  for (int j = 0; j < kJoints; ++j) {
    const double side = (j % 2 == 0) == (j / 2 % 2 == 0) ? 1.0 : -1.0;
    q0_rad(j) = side * (mpc::generated::kPositionLimit_rad[j] - kLimitMargin_rad);
  }
  return run_controller_workload(meter, q0_rad, ControllerWorkload::kAtLimits);
}

}  // namespace needle::timing
