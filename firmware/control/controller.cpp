#include "firmware/control/controller.hpp"

#include <cmath>
#include <limits>

#include "firmware/clik/target_motion.hpp"
#include "firmware/control/predicted_motion.hpp"
#include "firmware/control/untrusted_values.hpp"
#include "firmware/robot/dynamics.hpp"
#include "firmware/robot/kinematics.hpp"
#include "firmware/robot/rotation.hpp"

namespace needle::control {
namespace {

constexpr double kTs = kSamplePeriod_s;
// The tracker clock offset estimate follows a later-arriving clock by at most this per sample.
constexpr double kClockOffsetLeak_s = 1e-6;

class NullClock final : public StageClock {
 public:
  std::int64_t now_ns() override { return 0; }
};

bool finite3(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace

const char* describe(ConfigError error) {
  switch (error) {
    case ConfigError::kNone: return "ok";
    case ConfigError::kNoPath: return "no path samples";
    case ConfigError::kPathIndices: return "insertion indices not inside the path (start < end < samples)";
    case ConfigError::kClikParameters: return "CLIK parameters invalid";
    case ConfigError::kPredictor: return "GP predictor configuration invalid";
    case ConfigError::kModel: return "controller dynamics model not physically consistent";
    case ConfigError::kDelay: return "actuation_delay_cycles must be 0 or 1";
    case ConfigError::kTuning: return "blend time, observer gain or limits out of range";
  }
  return "unknown";
}

const char* stage_name(Stage stage) {
  switch (stage) {
    case Stage::kRead: return "read";
    case Stage::kGpUpdate: return "gp_update";
    case Stage::kGpPredict: return "gp_predict";
    case Stage::kPath: return "path";
    case Stage::kClik: return "clik";
    case Stage::kMpc: return "mpc";
    case Stage::kTorque: return "torque";
    case Stage::kSupervisor: return "supervisor_write";
    case Stage::kCount: break;
  }
  return "unknown";
}

Controller::Controller() : generator_(clik::ClikParameters{}) {}

ConfigError Controller::configure(const ControllerConfig& config) {
  configured_ = false;
  if (config.path == nullptr || config.path_samples < 2) return ConfigError::kNoPath;
  if (!(config.insertion_start_index < config.insertion_end_index &&
        config.insertion_end_index < config.path_samples))
    return ConfigError::kPathIndices;
  if (!clik::is_valid(config.clik)) return ConfigError::kClikParameters;
  const robot::DynamicsParameters* model = config.model != nullptr ? config.model : &robot::med7_cad_parameters();
  if (!robot::is_physically_consistent(*model)) return ConfigError::kModel;
  if (config.actuation_delay_cycles < 0 || config.actuation_delay_cycles > 1) return ConfigError::kDelay;
  if (!(config.motion_blend_s >= kTs && config.motion_blend_s <= 60.0) ||
      !(config.disturbance_observer_gain >= 0.0 && config.disturbance_observer_gain <= 1.0) ||
      !(config.max_disturbance_rad_s2 >= 0.0 && config.max_disturbance_rad_s2 <= 1000.0) ||
      !(config.tracker_latency_s >= 0.0 && config.tracker_latency_s <= 1.0) ||
      !(config.reference_smoothing_s >= 0.0 && config.reference_smoothing_s <= 1.0) ||
      !(config.supervisor.max_prediction_std_mm > 0.0 && config.supervisor.max_prediction_std_mm <= 100.0) ||
      !(config.tracker_outlier_gate_sigma >= 0.0 && config.tracker_outlier_gate_sigma <= 1e6) ||
      config.max_missing_feedback_cycles < 0)
    return ConfigError::kTuning;
  if (!predictor_.configure(config.predictor).ok()) return ConfigError::kPredictor;

  config_ = config;
  model_ = model;
  predictor_.reset();
  generator_ = clik::HorizonGenerator(config.clik);
  mpc_.reset();
  smoother_.set_time_constant(config.reference_smoothing_s);
  supervisor_ = Supervisor(config.supervisor);
  progress_.configure(config.path, config.path_samples);
  telemetry_ = Telemetry{};
  path_motion_ = PathMotion::kHold;
  follow_prediction_ = false;
  motion_blend_ = 0.0;
  retract_requested_ = false;
  have_measurement_ = false;
  prediction_150ms_std_.setZero();
  variance_age_cycles_ = kMaxVarianceAgeCycles;
  last_qdd_command_.setZero();
  applied_qdd_[0].setZero();
  applied_qdd_[1].setZero();
  applied_valid_[0] = applied_valid_[1] = false;
  disturbance_.setZero();
  missing_feedback_ = 0;
  tracking_age_ = 0;
  have_sample_ = false;
  last_measurement_.setZero();
  injected_cap_cycles_ = 0;
  deadline_missed_ = false;
  have_clock_offset_ = false;
  clock_offset_s_ = 0.0;
  have_previous_reference_ = false;
  previous_path_index_ = 0;
  cycle_ = 0;
  configured_ = true;
  return ConfigError::kNone;
}

void Controller::read_tracker(double now_s, ControllerIo& io) {
  Telemetry& tel = telemetry_;
  TrackerMeasurement sample;
  TrackerAccounting& account = tel.tracker_accounting;
  for (int i = 0; i < kMaxTrackerSamplesPerCycle && io.next_tracker_sample(sample); ++i) {
    ++tel.tracker_samples;
    ++account.received;
    if (!std::isfinite(sample.t_s) || !finite3(sample.position_m) || !sample.rotation.allFinite()) {
      ++account.rejected_not_finite;
      continue;
    }
    gp::TrackerSample g;
    g.t_s = sample.t_s;
    g.position_mm = sample.position_m * 1e3;
    g.abc_deg = gp::abc_deg_from_rotation(sample.rotation);
    g.valid = sample.valid;
    if (g.valid && config_.tracker_outlier_gate_sigma > 0.0) {
      const gp::Coordinates c = gp::relative_coordinates(config_.predictor.goal, gp::TrackedPose{g.position_mm, g.abc_deg});
      const double z = gate_.position_residual_sigma(predictor_, g.t_s, c);
      if (!(z <= config_.tracker_outlier_gate_sigma)) {  // NaN too
        ++account.rejected_outlier;
        ++tel.tracker_outliers;
        tel.max_abs_innovation = std::fmax(tel.max_abs_innovation, std::isfinite(z) ? z : 1e9);
        continue;
      }
    }
    const gp::SampleVerdict verdict = predictor_.add_sample(g);
    switch (verdict) {
      case gp::SampleVerdict::kAccepted: ++account.used; break;
      case gp::SampleVerdict::kFlaggedInvalid: ++account.rejected_flagged_invalid; break;
      case gp::SampleVerdict::kNotFinite: ++account.rejected_not_finite; break;
      case gp::SampleVerdict::kOutOfRange: ++account.rejected_out_of_range; break;
      case gp::SampleVerdict::kNotIncreasing: ++account.rejected_not_increasing; break;
      case gp::SampleVerdict::kNotConfigured: ++account.rejected_other; break;
    }
    if (verdict != gp::SampleVerdict::kAccepted) continue;
    ++tel.tracker_accepted;
    tel.new_sample = true;
    tel.last_sample_t_s = sample.t_s;
    last_measurement_ = gp::relative_coordinates(config_.predictor.goal, gp::TrackedPose{g.position_mm, g.abc_deg});
    have_sample_ = true;
    if (predictor_.has_innovation()) {
      const double m = max_abs(predictor_.last_innovation());
      // A NaN is kept, not masked, and not replaced by a later sample's finite value.
      if (!std::isnan(tel.max_abs_innovation) && !(m <= tel.max_abs_innovation)) tel.max_abs_innovation = m;
    }
    // A sample stamped t arrives at or after t + latency: the largest (t + latency - arrival)
    // seen is the tracker clock's offset against ours (0 when both count SYNC time).
    const double offset = sample.t_s + config_.tracker_latency_s - now_s;
    clock_offset_s_ = have_clock_offset_ ? std::fmax(clock_offset_s_ - kClockOffsetLeak_s, offset) : offset;
    have_clock_offset_ = true;
  }
  tracking_age_ = tel.tracker_accepted > 0 ? 0 : tracking_age_ + 1;
}

void Controller::drive_supervision_inputs(const JointMeasurements& m, SupervisorInputs& in) {
  using can::cia402::DriveState;
  in.drive_fault = false;
  in.drive_quick_stop = false;
  if (!m.drive_states_known) return;
  for (int j = 0; j < kJoints; ++j) {
    const DriveState s = m.drive_state[j];
    in.drive_fault = in.drive_fault || s == DriveState::kFault || s == DriveState::kFaultReactionActive;
    in.drive_quick_stop = in.drive_quick_stop || s == DriveState::kQuickStopActive;
  }
}

void Controller::fallback_reference(const robot::JointVector& q_rad) {
  for (int k = 0; k < kHorizonPoints; ++k) {
    reference_.q_rad.row(k) = q_rad.transpose();
    reference_.qd_rad_s.row(k).setZero();
  }
  reference_.qdd_rad_s2.setZero();
}

void Controller::step(double now_s, ControllerIo& io, StageClock* clock) {
  NullClock null_clock;
  StageClock& clk = clock != nullptr ? *clock : null_clock;
  const std::int64_t t_begin = clk.now_ns();
  std::int64_t t_mark = t_begin;
  Telemetry& tel = telemetry_;
  auto mark = [&](Stage stage) {
    const std::int64_t t = clk.now_ns();
    tel.stage_ns[static_cast<int>(stage)] = t - t_mark;
    t_mark = t;
  };

  ++cycle_;
  tel.cycle = cycle_;
  tel.t_s = now_s;
  tel.tracker_samples = 0;
  tel.tracker_accepted = 0;
  tel.new_sample = false;
  tel.max_abs_innovation = 0.0;
  tel.tracker_outliers = 0;
  tel.command_written = false;
  if (!configured_) {
    io.write(TorqueCommand{});
    tel.drives_enabled = false;
    return;
  }
  const robot::JointLimits& limits = config_.clik.limits;

  // ---- read and validate ------------------------------------------------------------------
  JointMeasurements m;
  const bool got = io.read_joints(m);
  const bool finite = m.q_rad.allFinite() && m.qd_rad_s.allFinite();
  const bool joints_ok = got && m.complete && finite;
  const robot::JointCheckResult position_check = robot::check_position(limits, m.q_rad);
  const robot::JointCheckResult velocity_check = robot::check_velocity(limits, m.qd_rad_s);
  tel.joints_valid = joints_ok;
  tel.joint_position_limit = joints_ok && !position_check.ok();
  tel.joint_velocity_limit = joints_ok && !velocity_check.ok();
  const bool non_finite_measurement = got && m.complete && !finite;
  const BusHealth health = io.health();

  // The state the plan starts from: measured, or (feedback missing) the last one propagated.
  robot::JointVector q = m.q_rad, qd = m.qd_rad_s;
  tel.following_error_rad_s = 0.0;
  if (joints_ok) {
    // Measured acceleration over the last period against the one the linearisation was asked
    // for over that period (plus the disturbance estimate): drives the disturbance observer,
    // and times Ts it is the following error a braked or seized joint shows at once.
    const int lag = config_.actuation_delay_cycles;
    if (have_measurement_ && missing_feedback_ == 0 && m.drives_enabled && applied_valid_[lag]) {
      const robot::JointVector measured = (qd - last_qd_rad_s_) / kTs;
      const robot::JointVector innovation = measured - applied_qdd_[lag] - disturbance_;
      tel.following_error_rad_s = kTs * max_abs(innovation);
      if (config_.disturbance_observer_gain > 0.0) {
        disturbance_ += config_.disturbance_observer_gain * innovation;
        disturbance_ = disturbance_.cwiseMax(-config_.max_disturbance_rad_s2).cwiseMin(config_.max_disturbance_rad_s2);
      }
    }
    missing_feedback_ = 0;
  } else if (have_measurement_) {
    ++missing_feedback_;
    const robot::JointVector a = applied_qdd_[0];
    q = last_q_rad_ + kTs * last_qd_rad_s_ + 0.5 * kTs * kTs * a;
    qd = last_qd_rad_s_ + kTs * a;
  } else {
    ++missing_feedback_;
  }
  tel.missing_feedback_cycles = missing_feedback_;
  const bool state_known = joints_ok || have_measurement_;
  if (state_known) {
    last_q_rad_ = q;
    last_qd_rad_s_ = qd;
    have_measurement_ = true;
  }
  tel.q_rad = q;
  tel.qd_rad_s = qd;
  if (state_known) {
    const robot::Pose tip = robot::tool_pose(q, config_.clik.flange_to_tool);
    tel.tip_position_m = tip.position_m;
    tel.tip_rotation = tip.rotation;
  }
  mark(Stage::kRead);
  read_tracker(now_s, io);  // takes each sample and adds it to the GP windows
  tel.tracking_age_cycles = tracking_age_;
  tel.tracker_clock_offset_s = clock_offset_s_;
  tel.last_measurement = last_measurement_;
  tel.gp_ready = predictor_.ready();
  mark(Stage::kGpUpdate);

  // ---- state at the start of actuation ------------------------------------------------------
  const double delay_s = config_.actuation_delay_cycles * kTs;
  robot::JointVector q_plan = q, qd_plan = qd;
  if (config_.actuation_delay_cycles > 0 && m.drives_enabled) {
    q_plan = q + delay_s * qd + 0.5 * delay_s * delay_s * last_qdd_command_;
    qd_plan = qd + delay_s * last_qdd_command_;
  }

  // ---- GP prediction at the horizon times -----------------------------------------------------
  const double horizon_start_tracker_s = now_s + clock_offset_s_ + delay_s;
  const bool have_prediction = predictor_.window_size() > 0;
  tel.prediction_valid = have_prediction;
  if (have_prediction) {
    // Only the supervisor reads a variance (the 150 ms point's); each costs an O(n^2) solve per
    // axis. A cycle that just inserted a tracker sample (the costliest cycle) carries the value of
    // the cycle before, unless that is kMaxVarianceAgeCycles old: the variance before a sample is
    // the larger one, so the carried value errs on the cautious side.
    const bool fresh_variance = !tel.new_sample || variance_age_cycles_ >= kMaxVarianceAgeCycles;
    predictor_.predict_horizon(horizon_start_tracker_s, prediction_,
                               fresh_variance ? gp::variance_at(kHorizonSteps) : 0u);
    if (fresh_variance) {
      for (int i = 0; i < kGpOutputs; ++i) {
        prediction_150ms_std_(i) = std_from_variance(prediction_.latent_variance(i, kHorizonSteps));
      }
      variance_age_cycles_ = 0;
    } else {
      ++variance_age_cycles_;
    }
    // Telemetry scores the GP itself, before the smoother.
    tel.prediction_target_t_s = horizon_start_tracker_s + kHorizonSteps * kTs;
    tel.prediction_150ms = prediction_.mean.col(kHorizonSteps);
    tel.prediction_150ms_std = prediction_150ms_std_;
    smoother_.apply(prediction_);
  } else {
    smoother_.reset();
  }
  tel.smoother_offset = smoother_.offset();
  const double blend_rate = (follow_prediction_ ? 1.0 : -1.0) / config_.motion_blend_s;
  MotionBlend blend{motion_blend_, blend_rate};
  if (config_.reactive) {
    motion_held(have_sample_ ? last_measurement_ : gp::Coordinates::Zero(), blend, motion_);
  } else if (have_prediction) {
    motion_from_prediction(prediction_, blend, motion_);
  } else {
    motion_.mean.setZero();
    motion_.rate.setZero();
  }
  tel.motion_blend = motion_blend_;
  mark(Stage::kGpPredict);

  // ---- path window -------------------------------------------------------------------------
  progress_.step(path_motion_, window_);
  tel.path_index = progress_.index();
  mark(Stage::kPath);

  // ---- CLIK over the horizon ------------------------------------------------------------------
  if (!generator_.started() && state_known) generator_.reset(q_plan);
  clik::ClikStatus clik_status = clik::ClikStatus::kNotStarted;
  if (generator_.started()) {
    if (!is_finite(motion_)) {
      motion_.mean.setZero();
      motion_.rate.setZero();
    }
    clik_status = generator_.generate(window_, motion_, reference_, diagnostics_);
    if (clik_status == clik::ClikStatus::kInvalidInput) {
      // Implausible prediction: follow the plain path this cycle.
      motion_.mean.setZero();
      motion_.rate.setZero();
      clik_status = generator_.generate(window_, motion_, reference_, diagnostics_);
    }
  }
  const bool reference_ok = clik_status == clik::ClikStatus::kOk || clik_status == clik::ClikStatus::kAccuracyLoss;
  if (!reference_ok) {
    fallback_reference(q_plan);
    generator_ = clik::HorizonGenerator(config_.clik);  // re-start from the measured state next cycle
  }
  tel.clik_status = clik_status;
  tel.clik_max_position_error_m = reference_ok ? diagnostics_.max_position_error_m : 0.0;
  tel.q_ref_rad = reference_.q_rad.row(0).transpose();
  tel.qd_ref_rad_s = reference_.qd_rad_s.row(0).transpose();

  // Composed reference for the measurement time: this horizon's point 0 without actuation
  // delay, the previous horizon's point 0 with one cycle of delay.
  const clik::CartesianReference current_reference = clik::compose_reference(
      window_[0], config_.clik.goal_position_m, motion_.mean.row(0).transpose(), motion_.rate.row(0).transpose());
  const clik::CartesianReference& reference_now =
      config_.actuation_delay_cycles == 0 ? current_reference : previous_reference_;
  tel.reference_valid = config_.actuation_delay_cycles == 0 || have_previous_reference_;
  tel.reference_path_index = config_.actuation_delay_cycles == 0 ? progress_.index() : previous_path_index_;
  if (tel.reference_valid && state_known) {
    tel.reference_position_m = reference_now.position_m;
    tel.reference_rotation = reference_now.rotation;
    tel.tip_error_vs_reference_m = (tel.tip_position_m - reference_now.position_m).norm();
    tel.tip_error_vs_reference_rad = robot::orientation_error_rad(reference_now.rotation, tel.tip_rotation).norm();
  }
  previous_reference_ = current_reference;
  previous_path_index_ = progress_.index();
  have_previous_reference_ = true;
  mark(Stage::kClik);

  // ---- MPC ---------------------------------------------------------------------------------
  mpc::JointState x;
  x << q_plan, qd_plan;
  for (int k = 0; k < kHorizonPoints; ++k) {
    xr_.row(k).head<kJoints>() = reference_.q_rad.row(k);
    xr_.row(k).tail<kJoints>() = reference_.qd_rad_s.row(k);
  }
  ur_ = reference_.qdd_rad_s2;
  mpc::MpcStep solved = mpc_.step(x, xr_, ur_);
  tel.mpc_status_injected = injected_cap_cycles_ > 0 && solved.status == mpc::SolveStatus::kConverged;
  if (injected_cap_cycles_ > 0) {
    --injected_cap_cycles_;
    if (tel.mpc_status_injected) solved.status = mpc::SolveStatus::kIterationCap;
  }
  robot::JointVector u = solved.input;
  if (solved.status == mpc::SolveStatus::kInvalidInput) u.setZero();
  tel.mpc_status = solved.status;
  tel.mpc_iterations = solved.max_newton_iterations;
  tel.qdd_command_rad_s2 = u;
  mark(Stage::kMpc);

  // ---- input-output linearisation and limits ------------------------------------------------
  const robot::JointVector qdd_linearised = u - disturbance_;
  const robot::JointVector tau_model = robot::inverse_dynamics_with_drives(*model_, q_plan, qd_plan, qdd_linearised);
  const robot::JointVector tau = robot::clamp_symmetric(tau_model, limits.torque_Nm);
  tel.torque_clipped = !(tau_model - tau).isZero(0.0) || !tau_model.allFinite();
  tel.disturbance_rad_s2 = disturbance_;
  mark(Stage::kTorque);

  // ---- supervisor and write -----------------------------------------------------------------
  SupervisorInputs in;
  in.drives_enabled = m.drives_enabled;
  in.gp_window_filled = predictor_.ready();
  // A gated outlier is evidence against the prediction too: it counts as a suspect sample.
  in.new_tracker_sample = (tel.new_sample && predictor_.has_innovation()) || tel.tracker_outliers > 0;
  in.innovation = tel.max_abs_innovation;
  in.prediction_std_mm = have_prediction ? max_abs(tel.prediction_150ms_std.head<3>()) : 0.0;
  in.tracking_age_cycles = tracking_age_;
  in.approach_done = progress_.index() >= config_.insertion_start_index;
  in.insertion_done = progress_.index() >= config_.insertion_end_index;
  in.retract_done = progress_.index() <= config_.insertion_start_index;
  in.retract_requested = retract_requested_;
  in.mpc_iteration_cap = solved.status == mpc::SolveStatus::kIterationCap;
  in.mpc_infeasible = solved.status == mpc::SolveStatus::kStateConstraintsSoftened;
  // Before the first measurement there is nothing to generate from (kNotStarted): no verdict.
  in.reference_failed = clik_status != clik::ClikStatus::kNotStarted && !reference_ok;
  in.reference_error_mm = reference_ok ? diagnostics_.max_position_error_m * 1e3 : 0.0;
  in.heartbeat_lost = health.heartbeat_lost ||
                      missing_feedback_ > static_cast<std::uint32_t>(config_.max_missing_feedback_cycles);
  in.drive_emergency = health.drive_emergency;
  in.bus_off = health.bus_off;
  in.rogue_sender = health.rogue_sender;
  in.command_not_sent = health.command_not_sent;
  in.tip_error_mm = tel.reference_valid && state_known ? tel.tip_error_vs_reference_m * 1e3 : 0.0;
  in.joint_limit_violated = tel.joint_position_limit || tel.joint_velocity_limit;
  in.non_finite_data = non_finite_measurement || !tau.allFinite() || !u.allFinite();
  drive_supervision_inputs(m, in);
  in.following_error_rad_s = tel.following_error_rad_s;
  in.deadline_missed = deadline_missed_;
  deadline_missed_ = false;
  const SupervisorOutputs out = supervisor_.step(in);
  if (out.mode == Mode::kRetract || out.mode == Mode::kHold) retract_requested_ = false;

  TorqueCommand command;
  command.enable = out.drives_enabled;
  command.torque_Nm = out.drives_enabled ? tau : robot::JointVector::Zero();
  io.write(command);
  tel.command_written = true;
  tel.torque_Nm = command.torque_Nm;
  tel.drives_enabled = command.enable;

  // ---- carry over --------------------------------------------------------------------------
  const bool actuating = out.drives_enabled && m.drives_enabled;
  last_qdd_command_ = actuating ? u : robot::JointVector::Zero();
  applied_qdd_[1] = applied_qdd_[0];
  applied_valid_[1] = applied_valid_[0];
  applied_qdd_[0] = qdd_linearised;
  applied_valid_[0] = actuating && !tel.torque_clipped;
  if (!actuating) disturbance_.setZero();
  path_motion_ = !out.advance_path ? PathMotion::kHold : (out.reverse_path ? PathMotion::kReverse : PathMotion::kForward);
  follow_prediction_ = out.follow_prediction;
  motion_blend_ = std::fmin(1.0, std::fmax(0.0, motion_blend_ + blend_rate * kTs));
  tel.mode = out.mode;
  tel.reason = supervisor_.hold_reason();
  tel.follow_prediction = out.follow_prediction;
  mark(Stage::kSupervisor);
  tel.total_ns = clk.now_ns() - t_begin;
}

}  // namespace needle::control
