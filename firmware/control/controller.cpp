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
    case ConfigError::kNone:
      return "ok";
    case ConfigError::kNoPath:
      return "no path samples";
    case ConfigError::kPathIndices:
      return "insertion indices not inside the path (start < end < samples)";
    case ConfigError::kClikParameters:
      return "CLIK parameters invalid";
    case ConfigError::kPredictor:
      return "GP predictor configuration invalid";
    case ConfigError::kModel:
      return "controller dynamics model not physically consistent";
    case ConfigError::kDelay:
      return "actuation_delay_cycles must be 0 or 1";
    case ConfigError::kTuning:
      return "blend time, observer gain, band calibration or limits out of range";
    case ConfigError::kMpcSolver:
      return "mpc_solver is not a known MPC solver";
  }
  return "unknown";
}

const char* stage_name(Stage stage) {
  switch (stage) {
    case Stage::kRead:
      return "read";
    case Stage::kGpUpdate:
      return "gp_update";
    case Stage::kGpPredict:
      return "gp_predict";
    case Stage::kPath:
      return "path";
    case Stage::kClik:
      return "clik";
    case Stage::kMpc:
      return "mpc";
    case Stage::kTorque:
      return "torque";
    case Stage::kSupervisor:
      return "supervisor_write";
    case Stage::kCount:
      break;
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
  const robot::DynamicsParameters* model =
      config.model != nullptr ? config.model : &robot::med7_cad_parameters();
  if (!robot::is_physically_consistent(*model)) return ConfigError::kModel;
  if (config.actuation_delay_cycles < 0 || config.actuation_delay_cycles > 1)
    return ConfigError::kDelay;
  if (!(config.motion_blend_s >= kTs && config.motion_blend_s <= 60.0) ||
      !(config.disturbance_observer_gain >= 0.0 && config.disturbance_observer_gain <= 1.0) ||
      !(config.max_disturbance_rad_s2 >= 0.0 && config.max_disturbance_rad_s2 <= 1000.0) ||
      !(config.tracker_latency_s >= 0.0 && config.tracker_latency_s <= 1.0) ||
      !(config.reference_smoothing_s >= 0.0 && config.reference_smoothing_s <= 1.0) ||
      !(config.supervisor.max_prediction_std_mm > 0.0 &&
        config.supervisor.max_prediction_std_mm <= 100.0) ||
      !(config.tracker_outlier_gate_sigma >= 0.0 && config.tracker_outlier_gate_sigma <= 1e6) ||
      !gp::BandCalibration::valid(config.band) ||
      !gp::InnovationCalibration::valid(config.innovation) ||
      config.max_missing_feedback_cycles < 0)
    return ConfigError::kTuning;
  if (!mpc::is_valid(config.mpc_solver)) return ConfigError::kMpcSolver;
  // step() runs one deferred predictor job per cycle (a GP axis's trim, the autoregressions'
  // refit, the stack's record), so the cycle a new bin opens does not pay them all.
  gp::MotionPredictorConfig predictor_config = config.predictor;
  predictor_config.deferred_work = true;
  if (!predictor_.configure(predictor_config).ok()) return ConfigError::kPredictor;

  config_ = config;
  config_.predictor = predictor_config;
  model_ = model;
  predictor_.reset();
  band_.configure(config.band);  // valid: checked with the tuning above
  innovation_scale_.configure(config.innovation);
  prediction_150ms_band_sd_.setZero();
  generator_ = clik::HorizonGenerator(config.clik);
  mpc_.set_solver(config.mpc_solver);  // also forgets the warm start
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
      const gp::Coordinates c = gp::relative_coordinates(config_.predictor.goal,
                                                         gp::TrackedPose{g.position_mm, g.abc_deg});
      const double z =
          gate_.position_residual_sigma(predictor_, g.t_s, c, innovation_scale_.sd_scale());
      if (!(z <= config_.tracker_outlier_gate_sigma)) {  // NaN too
        ++account.rejected_outlier;
        ++tel.tracker_outliers;
        tel.max_abs_innovation = std::fmax(tel.max_abs_innovation, std::isfinite(z) ? z : 1e9);
        continue;
      }
    }
    const gp::SampleVerdict verdict = predictor_.add_sample(g);
    switch (verdict) {
      case gp::SampleVerdict::kAccepted:
        ++account.used;
        break;
      case gp::SampleVerdict::kFlaggedInvalid:
        ++account.rejected_flagged_invalid;
        break;
      case gp::SampleVerdict::kNotFinite:
        ++account.rejected_not_finite;
        break;
      case gp::SampleVerdict::kOutOfRange:
        ++account.rejected_out_of_range;
        break;
      case gp::SampleVerdict::kNotIncreasing:
        ++account.rejected_not_increasing;
        break;
      case gp::SampleVerdict::kNotConfigured:
        ++account.rejected_other;
        break;
    }
    if (verdict != gp::SampleVerdict::kAccepted) continue;
    ++tel.tracker_accepted;
    tel.new_sample = true;
    tel.last_sample_t_s = sample.t_s;
    last_measurement_ =
        gp::relative_coordinates(config_.predictor.goal, gp::TrackedPose{g.position_mm, g.abc_deg});
    band_.observe(sample.t_s, last_measurement_);
    have_sample_ = true;
    if (predictor_.has_innovation()) {
      // Judged against the scale of the samples before it, then learnt from.
      const gp::Coordinates& innovation = predictor_.last_innovation();
      const double m =
          max_abs((innovation.array() / innovation_scale_.sd_scale().array()).matrix().eval());
      innovation_scale_.observe(sample.t_s, innovation);
      // A NaN is kept, not masked, and not replaced by a later sample's finite value.
      if (!std::isnan(tel.max_abs_innovation) && !(m <= tel.max_abs_innovation))
        tel.max_abs_innovation = m;
    }
    // A sample stamped t arrives at or after t + latency: the largest (t + latency - arrival)
    // seen is the tracker clock's offset against ours (0 when both count SYNC time).
    const double offset = sample.t_s + config_.tracker_latency_s - now_s;
    clock_offset_s_ =
        have_clock_offset_ ? std::fmax(clock_offset_s_ - kClockOffsetLeak_s, offset) : offset;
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
    in.drive_fault =
        in.drive_fault || s == DriveState::kFault || s == DriveState::kFaultReactionActive;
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

  ControllerCycle c;
  sense_joints(io, c);
  mark(Stage::kRead);
  read_tracker(now_s, io);  // takes each sample and adds it to the GP windows
  predictor_.deferred_step(telemetry_.new_sample);  // at most one deferred job (deferred_work)
  mark(Stage::kGpUpdate);
  predict(now_s, c);
  mark(Stage::kGpPredict);
  progress_.step(path_motion_, window_);
  mark(Stage::kPath);
  generate_reference(c);
  mark(Stage::kClik);
  solve(c);
  mark(Stage::kMpc);
  linearise(c);
  mark(Stage::kTorque);
  supervise(c);
  actuate(io, c);
  record(c);
  carry_over(c);
  mark(Stage::kSupervisor);
  tel.total_ns = clk.now_ns() - t_begin;
}

// ---- sense: read and validate the joints; the state the plan starts from --------------------
void Controller::sense_joints(ControllerIo& io, ControllerCycle& c) {
  const robot::JointLimits& limits = config_.clik.limits;
  JointMeasurements& m = c.m;
  const bool got = io.read_joints(m);
  const bool finite = m.q_rad.allFinite() && m.qd_rad_s.allFinite();
  c.joints_ok = got && m.complete && finite;
  const robot::JointCheckResult position_check = robot::check_position(limits, m.q_rad);
  const robot::JointCheckResult velocity_check = robot::check_velocity(limits, m.qd_rad_s);
  c.position_limit = c.joints_ok && !position_check.ok();
  c.velocity_limit = c.joints_ok && !velocity_check.ok();
  c.non_finite_measurement = got && m.complete && !finite;
  c.health = io.health();

  // The state the plan starts from: measured, or (feedback missing) the last one propagated.
  robot::JointVector& q = c.q_rad;
  robot::JointVector& qd = c.qd_rad_s;
  q = m.q_rad;
  qd = m.qd_rad_s;
  if (c.joints_ok) {
    // Measured acceleration over the last period against the one the linearisation was asked
    // for over that period (plus the disturbance estimate): drives the disturbance observer,
    // and times Ts it is the following error a braked or seized joint shows at once.
    const int lag = config_.actuation_delay_cycles;
    if (have_measurement_ && missing_feedback_ == 0 && m.drives_enabled && applied_valid_[lag]) {
      const robot::JointVector measured = (qd - last_qd_rad_s_) / kTs;
      const robot::JointVector innovation = measured - applied_qdd_[lag] - disturbance_;
      c.following_error_rad_s = kTs * max_abs(innovation);
      if (config_.disturbance_observer_gain > 0.0) {
        disturbance_ += config_.disturbance_observer_gain * innovation;
        disturbance_ = disturbance_.cwiseMax(-config_.max_disturbance_rad_s2)
                           .cwiseMin(config_.max_disturbance_rad_s2);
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
  c.state_known = c.joints_ok || have_measurement_;
  if (c.state_known) {
    last_q_rad_ = q;
    last_qd_rad_s_ = qd;
    have_measurement_ = true;
    c.tip = robot::tool_pose(q, config_.clik.flange_to_tool);
  }
}

// ---- predict: the state at the start of actuation, the GP at the horizon times -------------
// The 150 ms latent std (the supervisor's), and the band: this prediction waits in band_ for its
// target time, and the errors of those that passed scale its predictive variance.
void Controller::update_band(const ControllerCycle& c) {
  gp::Coordinates predictive_variance;
  for (int i = 0; i < kGpOutputs; ++i) {
    const double latent = prediction_.latent_variance(i, kHorizonSteps);
    prediction_150ms_std_(i) = std_from_variance(latent);
    predictive_variance(i) = prediction_150ms_std_(i) * prediction_150ms_std_(i) +
                             predictor_.axis(i).kernel().noise_variance();
  }
  band_.record(c.prediction_target_t_s, c.prediction_150ms, predictive_variance);
  prediction_150ms_band_sd_ =
      (band_.variance_scale().array() * predictive_variance.array()).sqrt().matrix();
}

void Controller::predict(double now_s, ControllerCycle& c) {
  const double delay_s = config_.actuation_delay_cycles * kTs;
  c.q_plan_rad = c.q_rad;
  c.qd_plan_rad_s = c.qd_rad_s;
  if (config_.actuation_delay_cycles > 0 && c.m.drives_enabled) {
    c.q_plan_rad = c.q_rad + delay_s * c.qd_rad_s + 0.5 * delay_s * delay_s * last_qdd_command_;
    c.qd_plan_rad_s = c.qd_rad_s + delay_s * last_qdd_command_;
  }

  const double horizon_start_tracker_s = now_s + clock_offset_s_ + delay_s;
  c.have_prediction = predictor_.window_size() > 0;
  if (c.have_prediction) {
    // Only the supervisor reads a variance (the 150 ms point's); each costs an O(n^2) solve per
    // axis. A cycle that just inserted a tracker sample (the costliest cycle) carries the value of
    // the cycle before, unless that is kMaxVarianceAgeCycles old: the variance before a sample is
    // the larger one, so the carried value errs on the cautious side.
    const bool fresh_variance =
        !telemetry_.new_sample || variance_age_cycles_ >= kMaxVarianceAgeCycles;
    predictor_.predict_horizon(horizon_start_tracker_s, prediction_,
                               fresh_variance ? gp::variance_at(kHorizonSteps) : 0u);
    // Telemetry scores the GP itself, before the smoother.
    c.prediction_target_t_s = horizon_start_tracker_s + kHorizonSteps * kTs;
    c.prediction_150ms = prediction_.mean.col(kHorizonSteps);
    if (fresh_variance) {
      update_band(c);
      variance_age_cycles_ = 0;
    } else {
      ++variance_age_cycles_;
    }
    smoother_.apply(prediction_);
  } else {
    smoother_.reset();
  }
  c.blend_rate_per_s = (follow_prediction_ ? 1.0 : -1.0) / config_.motion_blend_s;
  MotionBlend blend{motion_blend_, c.blend_rate_per_s};
  if (config_.reactive) {
    motion_held(have_sample_ ? last_measurement_ : gp::Coordinates::Zero(), blend, motion_);
  } else if (c.have_prediction) {
    motion_from_prediction(prediction_, blend, motion_);
  } else {
    motion_.mean.setZero();
    motion_.rate.setZero();
  }
}

// ---- reference: CLIK over the horizon, the composed reference for the measurement time -----
void Controller::generate_reference(ControllerCycle& c) {
  if (!generator_.started() && c.state_known) generator_.reset(c.q_plan_rad);
  c.clik_status = clik::ClikStatus::kNotStarted;
  if (generator_.started()) {
    if (!is_finite(motion_)) {
      motion_.mean.setZero();
      motion_.rate.setZero();
    }
    c.clik_status = generator_.generate(window_, motion_, reference_, diagnostics_);
    if (c.clik_status == clik::ClikStatus::kInvalidInput) {
      // Implausible prediction: follow the plain path this cycle.
      motion_.mean.setZero();
      motion_.rate.setZero();
      c.clik_status = generator_.generate(window_, motion_, reference_, diagnostics_);
    }
  }
  c.reference_ok =
      c.clik_status == clik::ClikStatus::kOk || c.clik_status == clik::ClikStatus::kAccuracyLoss;
  if (!c.reference_ok) {
    fallback_reference(c.q_plan_rad);
    generator_ =
        clik::HorizonGenerator(config_.clik);  // re-start from the measured state next cycle
  }

  // Composed reference for the measurement time: this horizon's point 0 without actuation
  // delay, the previous horizon's point 0 with one cycle of delay.
  const clik::CartesianReference current_reference =
      clik::compose_reference(window_[0], config_.clik.goal_position_m,
                              motion_.mean.row(0).transpose(), motion_.rate.row(0).transpose());
  const clik::CartesianReference& reference_now =
      config_.actuation_delay_cycles == 0 ? current_reference : previous_reference_;
  c.reference_valid = config_.actuation_delay_cycles == 0 || have_previous_reference_;
  c.reference_path_index =
      config_.actuation_delay_cycles == 0 ? progress_.index() : previous_path_index_;
  if (c.reference_valid && c.state_known) {
    c.reference_position_m = reference_now.position_m;
    c.reference_rotation = reference_now.rotation;
    c.tip_error_m = (c.tip.position_m - reference_now.position_m).norm();
    c.tip_error_rad = robot::orientation_error_rad(reference_now.rotation, c.tip.rotation).norm();
  }
  previous_reference_ = current_reference;
  previous_path_index_ = progress_.index();
  have_previous_reference_ = true;
}

// ---- solve: the tracking MPC from the planned state ----------------------------------------
void Controller::solve(ControllerCycle& c) {
  mpc::JointState x;
  x << c.q_plan_rad, c.qd_plan_rad_s;
  for (int k = 0; k < kHorizonPoints; ++k) {
    xr_.row(k).head<kJoints>() = reference_.q_rad.row(k);
    xr_.row(k).tail<kJoints>() = reference_.qd_rad_s.row(k);
  }
  ur_ = reference_.qdd_rad_s2;
  c.solved = mpc_.step(x, xr_, ur_);
  c.mpc_status_injected =
      injected_cap_cycles_ > 0 && c.solved.status == mpc::SolveStatus::kConverged;
  if (injected_cap_cycles_ > 0) {
    --injected_cap_cycles_;
    if (c.mpc_status_injected) c.solved.status = mpc::SolveStatus::kIterationCap;
  }
  c.u = c.solved.input;
  if (c.solved.status == mpc::SolveStatus::kInvalidInput) c.u.setZero();
}

// ---- actuate (1): input-output linearisation and torque limits -----------------------------
void Controller::linearise(ControllerCycle& c) {
  c.qdd_linearised = c.u - disturbance_;
  const robot::JointVector tau_model =
      robot::inverse_dynamics_with_drives(*model_, c.q_plan_rad, c.qd_plan_rad_s, c.qdd_linearised);
  c.tau_Nm = robot::clamp_symmetric(tau_model, config_.clik.limits.torque_Nm);
  c.torque_clipped = !(tau_model - c.tau_Nm).isZero(0.0) || !tau_model.allFinite();
}

// ---- supervise: the supervisor's inputs and its step ---------------------------------------
void Controller::supervise(ControllerCycle& c) {
  const Telemetry& tel = telemetry_;  // the tracker's accounting of this cycle (read_tracker)
  SupervisorInputs in;
  in.drives_enabled = c.m.drives_enabled;
  in.gp_window_filled = predictor_.ready();
  // A gated outlier is evidence against the prediction too: it counts as a suspect sample.
  in.new_tracker_sample =
      (tel.new_sample && predictor_.has_innovation()) || tel.tracker_outliers > 0;
  in.innovation = tel.max_abs_innovation;
  in.prediction_std_mm = c.have_prediction ? max_abs(prediction_150ms_std_.head<3>()) : 0.0;
  in.tracking_age_cycles = tracking_age_;
  in.approach_done = progress_.index() >= config_.insertion_start_index;
  in.insertion_done = progress_.index() >= config_.insertion_end_index;
  in.retract_done = progress_.index() <= config_.insertion_start_index;
  in.retract_requested = retract_requested_;
  in.mpc_iteration_cap = c.solved.status == mpc::SolveStatus::kIterationCap;
  in.mpc_infeasible = c.solved.status == mpc::SolveStatus::kStateConstraintsSoftened;
  in.mpc_state_rows_violated = c.solved.status == mpc::SolveStatus::kStateRowsViolated;
  // Before the first measurement there is nothing to generate from (kNotStarted): no verdict.
  in.reference_failed = c.clik_status != clik::ClikStatus::kNotStarted && !c.reference_ok;
  in.reference_error_mm = c.reference_ok ? diagnostics_.max_position_error_m * 1e3 : 0.0;
  in.heartbeat_lost =
      c.health.heartbeat_lost ||
      missing_feedback_ > static_cast<std::uint32_t>(config_.max_missing_feedback_cycles);
  in.drive_emergency = c.health.drive_emergency;
  in.bus_off = c.health.bus_off;
  in.rogue_sender = c.health.rogue_sender;
  in.command_not_sent = c.health.command_not_sent;
  in.tip_error_mm = c.reference_valid && c.state_known ? c.tip_error_m * 1e3 : 0.0;
  in.joint_limit_violated = c.position_limit || c.velocity_limit;
  in.non_finite_data = c.non_finite_measurement || !c.tau_Nm.allFinite() || !c.u.allFinite();
  drive_supervision_inputs(c.m, in);
  in.following_error_rad_s = c.following_error_rad_s;
  in.deadline_missed = deadline_missed_;
  deadline_missed_ = false;
  c.out = supervisor_.step(in);
  if (c.out.mode == Mode::kRetract || c.out.mode == Mode::kHold) retract_requested_ = false;
}

// ---- actuate (2): the torque command as the supervisor allows it --------------------------
void Controller::actuate(ControllerIo& io, ControllerCycle& c) {
  c.command.enable = c.out.drives_enabled;
  c.command.torque_Nm = c.out.drives_enabled ? c.tau_Nm : robot::JointVector::Zero();
  io.write(c.command);
}

// ---- what the next cycle starts from -------------------------------------------------------
void Controller::carry_over(const ControllerCycle& c) {
  const bool actuating = c.out.drives_enabled && c.m.drives_enabled;
  last_qdd_command_ = actuating ? c.u : robot::JointVector::Zero();
  applied_qdd_[1] = applied_qdd_[0];
  applied_valid_[1] = applied_valid_[0];
  applied_qdd_[0] = c.qdd_linearised;
  applied_valid_[0] = actuating && !c.torque_clipped;
  if (!actuating) disturbance_.setZero();
  path_motion_ = !c.out.advance_path
                     ? PathMotion::kHold
                     : (c.out.reverse_path ? PathMotion::kReverse : PathMotion::kForward);
  follow_prediction_ = c.out.follow_prediction;
  motion_blend_ = std::fmin(1.0, std::fmax(0.0, motion_blend_ + c.blend_rate_per_s * kTs));
}

}  // namespace needle::control
