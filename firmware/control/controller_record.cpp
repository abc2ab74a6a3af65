// Controller::record: the telemetry of one cycle, from what the stages computed (ControllerCycle)
// and the state they left. Fields a stage did not compute this cycle keep their last value, as
// the conditions below say (tip pose without a state, prediction without a GP window, reference
// without a valid composition).
#include "firmware/control/controller.hpp"

namespace needle::control {

void Controller::record(const ControllerCycle& c) {
  Telemetry& tel = telemetry_;
  // sense
  tel.joints_valid = c.joints_ok;
  tel.joint_position_limit = c.position_limit;
  tel.joint_velocity_limit = c.velocity_limit;
  tel.following_error_rad_s = c.following_error_rad_s;
  tel.missing_feedback_cycles = missing_feedback_;
  tel.q_rad = c.q_rad;
  tel.qd_rad_s = c.qd_rad_s;
  if (c.state_known) {
    tel.tip_position_m = c.tip.position_m;
    tel.tip_rotation = c.tip.rotation;
  }
  tel.tracking_age_cycles = tracking_age_;
  tel.tracker_clock_offset_s = clock_offset_s_;
  tel.last_measurement = last_measurement_;
  tel.gp_ready = predictor_.ready();
  tel.innovation_sd_scale = innovation_scale_.sd_scale();

  // predict
  tel.prediction_valid = c.have_prediction;
  if (c.have_prediction) {
    tel.prediction_target_t_s = c.prediction_target_t_s;
    tel.prediction_150ms = c.prediction_150ms;
    tel.prediction_150ms_std = prediction_150ms_std_;
    tel.prediction_150ms_band_sd = prediction_150ms_band_sd_;
    tel.band_errors_scored = band_.scored();
  }
  tel.smoother_offset = smoother_.offset();
  tel.motion_blend = motion_blend_;  // before carry_over() moves it
  tel.path_index = progress_.index();

  // reference
  tel.clik_status = c.clik_status;
  tel.clik_max_position_error_m = c.reference_ok ? diagnostics_.max_position_error_m : 0.0;
  tel.clik_locked_joints = c.reference_ok ? diagnostics_.max_locked_joints : 0;
  tel.q_ref_rad = reference_.q_rad.row(0).transpose();
  tel.qd_ref_rad_s = reference_.qd_rad_s.row(0).transpose();
  tel.reference_valid = c.reference_valid;
  tel.reference_path_index = c.reference_path_index;
  if (c.reference_valid && c.state_known) {
    tel.reference_position_m = c.reference_position_m;
    tel.reference_rotation = c.reference_rotation;
    tel.tip_error_vs_reference_m = c.tip_error_m;
    tel.tip_error_vs_reference_rad = c.tip_error_rad;
  }

  // solve and actuate
  tel.mpc_status_injected = c.mpc_status_injected;
  tel.mpc_status = c.solved.status;
  tel.mpc_iterations = c.solved.max_newton_iterations;
  tel.qdd_command_rad_s2 = c.u;
  tel.torque_clipped = c.torque_clipped;
  tel.disturbance_rad_s2 = disturbance_;  // before carry_over() may zero it
  tel.command_written = true;
  tel.torque_Nm = c.command.torque_Nm;
  tel.drives_enabled = c.command.enable;

  // supervise
  tel.mode = c.out.mode;
  tel.reason = supervisor_.hold_reason();
  tel.follow_prediction = c.out.follow_prediction;
}

}  // namespace needle::control
