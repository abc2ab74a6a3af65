#include "firmware/control/supervisor.hpp"

namespace needle::control {

const char* mode_name(Mode mode) {
  switch (mode) {
    case Mode::kStartup:
      return "startup";
    case Mode::kApproach:
      return "approach";
    case Mode::kInsertion:
      return "insertion";
    case Mode::kHold:
      return "hold";
    case Mode::kRetract:
      return "retract";
    case Mode::kFaultStop:
      return "fault_stop";
  }
  return "unknown";
}

const char* reason_name(Reason reason) {
  switch (reason) {
    case Reason::kNone:
      return "none";
    case Reason::kReady:
      return "ready";
    case Reason::kApproachDone:
      return "approach_done";
    case Reason::kInsertionComplete:
      return "insertion_complete";
    case Reason::kPredictionUntrusted:
      return "prediction_untrusted";
    case Reason::kPredictionUncertain:
      return "prediction_uncertain";
    case Reason::kTrackingStale:
      return "tracking_stale";
    case Reason::kMpcIterationCap:
      return "mpc_iteration_cap";
    case Reason::kMpcInfeasible:
      return "mpc_infeasible";
    case Reason::kMpcStateRowsViolated:
      return "mpc_state_rows_violated";
    case Reason::kTrustRestored:
      return "trust_restored";
    case Reason::kHoldTooLong:
      return "hold_too_long";
    case Reason::kRetractRequested:
      return "retract_requested";
    case Reason::kRetractDone:
      return "retract_done";
    case Reason::kHeartbeatLost:
      return "heartbeat_lost";
    case Reason::kDriveEmergency:
      return "drive_emergency";
    case Reason::kBusOff:
      return "bus_off";
    case Reason::kJointLimit:
      return "joint_limit";
    case Reason::kNonFiniteData:
      return "non_finite_data";
    case Reason::kRogueSender:
      return "rogue_sender";
    case Reason::kReferenceUnreachable:
      return "reference_unreachable";
    case Reason::kDriveFault:
      return "drive_fault";
    case Reason::kDriveQuickStop:
      return "drive_quick_stop";
    case Reason::kDriveDisabled:
      return "drive_disabled";
    case Reason::kFollowingError:
      return "following_error";
    case Reason::kDeadlineMiss:
      return "deadline_miss";
    case Reason::kCommandNotSent:
      return "command_not_sent";
    case Reason::kTipErrorTooLarge:
      return "tip_error_too_large";
  }
  return "unknown";
}

const Transition& TransitionLog::at(int i) const {
  const std::uint64_t oldest = total < kCapacity ? 0 : total - kCapacity;
  return entries[(oldest + static_cast<std::uint64_t>(i)) % kCapacity];
}

void TransitionLog::push(const Transition& transition) {
  entries[total % kCapacity] = transition;
  ++total;
}

Supervisor::Supervisor(const SupervisorConfig& config) : config_(config) {}

void Supervisor::enter(Mode mode, Reason reason) {
  log_.push(Transition{cycle_, mode_, mode, reason});
  mode_ = mode;
  hold_cycles_ = 0;
  trusted_cycles_ = 0;
  last_cause_ = reason;
  if (mode == Mode::kHold || mode == Mode::kFaultStop) {
    hold_reason_ = reason;
  } else {
    hold_reason_ = Reason::kNone;
  }
}

Reason Supervisor::fault_reason(const SupervisorInputs& in) const {
  if (in.non_finite_data) return Reason::kNonFiniteData;
  if (in.bus_off) return Reason::kBusOff;
  if (in.rogue_sender) return Reason::kRogueSender;
  if (in.heartbeat_lost) return Reason::kHeartbeatLost;
  if (in.drive_emergency) return Reason::kDriveEmergency;
  if (in.drive_fault) return Reason::kDriveFault;
  if (in.command_not_sent) return Reason::kCommandNotSent;
  if (in.joint_limit_violated) return Reason::kJointLimit;
  if (deadline_misses_in_row_ >= config_.deadline_miss_stop_cycles) return Reason::kDeadlineMiss;
  // After start-up every drive must follow its command every cycle.
  if (mode_ != Mode::kStartup) {
    if (in.drive_quick_stop) return Reason::kDriveQuickStop;
    if (!in.drives_enabled) return Reason::kDriveDisabled;
    if (!(in.following_error_rad_s <= config_.max_following_error_rad_s))
      return Reason::kFollowingError;  // NaN too
  }
  return Reason::kNone;
}

// Updates the strike counters with this cycle's evidence; returns why the prediction or the
// solver cannot be trusted now, or kNone.
Reason Supervisor::distrust_reason(const SupervisorInputs& in) {
  if (in.new_tracker_sample) {
    const double magnitude = in.innovation < 0.0 ? -in.innovation : in.innovation;
    // NaN or Inf is no evidence of trust: a strike, never a reset.
    innovation_strikes_ = magnitude <= config_.innovation_threshold ? 0 : innovation_strikes_ + 1;
  }
  mpc_cap_strikes_ = in.mpc_iteration_cap ? mpc_cap_strikes_ + 1 : 0;

  if (in.tracking_age_cycles > config_.tracking_stale_cycles) return Reason::kTrackingStale;
  if (innovation_strikes_ >= config_.innovation_strikes) return Reason::kPredictionUntrusted;
  if (!(in.prediction_std_mm <= config_.max_prediction_std_mm))
    return Reason::kPredictionUncertain;  // NaN too
  if (in.reference_failed || !(in.reference_error_mm <= config_.max_reference_error_mm))
    return Reason::kReferenceUnreachable;
  if (mode_ == Mode::kInsertion && !(in.tip_error_mm <= config_.max_tip_error_mm))
    return Reason::kTipErrorTooLarge;
  if (in.mpc_infeasible) return Reason::kMpcInfeasible;
  if (in.mpc_state_rows_violated) return Reason::kMpcStateRowsViolated;
  if (mpc_cap_strikes_ >= config_.mpc_cap_strikes) return Reason::kMpcIterationCap;
  if (deadline_misses_in_row_ >= config_.deadline_miss_hold_cycles) return Reason::kDeadlineMiss;
  return Reason::kNone;
}

bool Supervisor::trust_restored(const SupervisorInputs& in) {
  (void)in;
  ++trusted_cycles_;
  return trusted_cycles_ >= config_.resume_cycles;
}

SupervisorOutputs Supervisor::step(const SupervisorInputs& in) {
  ++cycle_;
  deadline_misses_in_row_ = in.deadline_missed ? deadline_misses_in_row_ + 1 : 0;
  const Reason fault = fault_reason(in);
  if (fault != Reason::kNone && mode_ != Mode::kFaultStop) enter(Mode::kFaultStop, fault);

  const Reason distrust = distrust_reason(in);
  if (distrust != Reason::kNone) trusted_cycles_ = 0;

  switch (mode_) {
    case Mode::kStartup:
      if (in.drives_enabled && in.gp_window_filled && distrust == Reason::kNone)
        enter(Mode::kApproach, Reason::kReady);
      break;
    case Mode::kApproach:
    case Mode::kInsertion:
      if (in.retract_requested && mode_ == Mode::kInsertion) {
        enter(Mode::kRetract, Reason::kRetractRequested);
      } else if (distrust != Reason::kNone) {
        resume_mode_ = mode_;
        enter(Mode::kHold, distrust);
      } else if (mode_ == Mode::kApproach && in.approach_done) {
        enter(Mode::kInsertion, Reason::kApproachDone);
      } else if (mode_ == Mode::kInsertion && in.insertion_done) {
        enter(Mode::kHold, Reason::kInsertionComplete);
      }
      break;
    case Mode::kHold: {
      const bool planned_hold =
          hold_reason_ == Reason::kInsertionComplete || hold_reason_ == Reason::kRetractDone;
      ++hold_cycles_;
      if (in.retract_requested && hold_reason_ != Reason::kRetractDone) {
        enter(Mode::kRetract, Reason::kRetractRequested);
      } else if (!planned_hold) {
        // The path is fixed for the intervention: a part of it that CLIK could not follow
        // will not become reachable by waiting (and holding, the window no longer looks
        // ahead at it), so that hold never resumes by itself: retract after max_hold_cycles.
        const bool resumable = hold_reason_ != Reason::kReferenceUnreachable &&
                               hold_reason_ != Reason::kTipErrorTooLarge;
        if (distrust != Reason::kNone && distrust != last_cause_) {
          // Same mode, new cause: logged as a transition; a latched cause is kept.
          if (resumable) hold_reason_ = distrust;
          last_cause_ = distrust;
          log_.push(Transition{cycle_, Mode::kHold, Mode::kHold, distrust});
        }
        if (resumable && distrust == Reason::kNone && trust_restored(in)) {
          enter(resume_mode_, Reason::kTrustRestored);
        } else if (hold_cycles_ > config_.max_hold_cycles && resume_mode_ == Mode::kInsertion) {
          enter(Mode::kRetract, Reason::kHoldTooLong);
        }
      }
      break;
    }
    case Mode::kRetract:
      if (in.retract_done) enter(Mode::kHold, Reason::kRetractDone);
      break;
    case Mode::kFaultStop:
      break;  // latched until the system is restarted
  }

  SupervisorOutputs out;
  out.mode = mode_;
  out.drives_enabled = mode_ != Mode::kFaultStop;
  out.advance_path =
      mode_ == Mode::kApproach || mode_ == Mode::kInsertion || mode_ == Mode::kRetract;
  out.reverse_path = mode_ == Mode::kRetract;
  // The predicted motion is followed while it is trusted, also when holding at the goal.
  out.follow_prediction =
      mode_ != Mode::kStartup && mode_ != Mode::kFaultStop && distrust != Reason::kTrackingStale &&
      distrust != Reason::kPredictionUntrusted &&
      !(mode_ == Mode::kHold &&
        (hold_reason_ == Reason::kTrackingStale || hold_reason_ == Reason::kPredictionUntrusted));
  return out;
}

}  // namespace needle::control
