#pragma once
// What the controller did in one cycle, for logging and the operator's display. Plain data,
// overwritten every step() (the host copies what it wants to keep).
#include <cstdint>

#include "firmware/clik/clik_types.hpp"
#include "firmware/control/supervisor.hpp"
#include "firmware/gp/pose_coordinates.hpp"
#include "firmware/mpc/joint_qp.hpp"
#include "firmware/robot/types.hpp"

namespace needle::control {

enum class Stage : std::uint8_t {
  kRead,        // joint states, tracker samples, health; validation
  kGpUpdate,    // add_sample of the new tracker samples
  kGpPredict,   // predict_horizon and the SI motion for CLIK
  kPath,        // path window
  kClik,        // reference generation over the horizon
  kMpc,         // tracking MPC
  kTorque,      // input-output linearisation and limits
  kSupervisor,  // supervisor and write
  kCount
};
inline constexpr int kStageCount = static_cast<int>(Stage::kCount);
const char* stage_name(Stage stage);

// Every tracker sample the controller was handed, by fate (cumulative since configure()):
// received = used + the rejections, always.
struct TrackerAccounting {
  std::uint64_t received = 0;
  std::uint64_t used = 0;                      // entered the GP windows
  std::uint64_t rejected_not_finite = 0;       // NaN/Inf in time, position or rotation
  std::uint64_t rejected_flagged_invalid = 0;  // the tracker's own flag (occlusion)
  std::uint64_t rejected_out_of_range = 0;     // farther from p_goal than the predictor accepts
  std::uint64_t rejected_not_increasing = 0;   // time stamp not after the newest in the window
  std::uint64_t rejected_outlier = 0;          // outside the innovation gate (outlier_gate.hpp)
  std::uint64_t rejected_other = 0;            // predictor not configured
  std::uint64_t rejected() const {
    return rejected_not_finite + rejected_flagged_invalid + rejected_out_of_range +
           rejected_not_increasing + rejected_outlier + rejected_other;
  }
};

struct Telemetry {
  std::uint64_t cycle = 0;
  double t_s = 0.0;  // controller time of the measurement

  // Supervisor decision taken at the end of this cycle.
  Mode mode = Mode::kStartup;
  Reason reason = Reason::kNone;  // cause of the current hold / fault stop
  bool follow_prediction = false;
  double motion_blend = 0.0;  // 0..1 share of the predicted motion in the reference
  std::size_t path_index = 0;

  // Measurement and the pose of the needle tip it implies.
  robot::JointVector q_rad = robot::JointVector::Zero();
  robot::JointVector qd_rad_s = robot::JointVector::Zero();
  Eigen::Vector3d tip_position_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d tip_rotation = Eigen::Matrix3d::Identity();
  bool joints_valid = false;
  bool joint_position_limit = false;
  bool joint_velocity_limit = false;
  std::uint32_t missing_feedback_cycles = 0;
  // Largest |measured - expected| joint velocity this cycle (0 when not actuated last cycle).
  double following_error_rad_s = 0.0;

  // The composed Cartesian reference for the measurement time, and the tip's error against it.
  Eigen::Vector3d reference_position_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d reference_rotation = Eigen::Matrix3d::Identity();
  double tip_error_vs_reference_m = 0.0;
  double tip_error_vs_reference_rad = 0.0;
  bool reference_valid = false;
  std::size_t reference_path_index = 0;  // path sample the reference above was composed from

  // Tracker and GP.
  int tracker_samples = 0;  // arrived this cycle
  int tracker_accepted = 0;
  bool new_sample = false;
  double last_sample_t_s = 0.0;                                // tracker clock
  gp::Coordinates last_measurement = gp::Coordinates::Zero();  // mm / deg relative to p_goal
  double max_abs_innovation = 0.0;  // of accepted samples and of those the gate rejected
  // Factor on the model's sd in both innovation gates (innovation_calibration.hpp), per axis.
  gp::Coordinates innovation_sd_scale = gp::Coordinates::Ones();
  int tracker_outliers = 0;  // samples the innovation gate rejected this cycle
  TrackerAccounting tracker_accounting;
  std::uint32_t tracking_age_cycles = 0;
  bool gp_ready = false;
  double tracker_clock_offset_s = 0.0;
  // Prediction for horizon point N (150 ms after the first horizon point), relative to p_goal.
  double prediction_target_t_s = 0.0;                              // tracker clock
  gp::Coordinates prediction_150ms = gp::Coordinates::Zero();      // mm / deg
  gp::Coordinates prediction_150ms_std = gp::Coordinates::Zero();  // latent std, mm / deg
  // Predictive sd (noise included) calibrated on the errors known so far: the displayed band.
  gp::Coordinates prediction_150ms_band_sd = gp::Coordinates::Zero();  // mm / deg
  std::uint32_t band_errors_scored = 0;  // predictions whose error the band has learnt from
  gp::Coordinates smoother_offset =
      gp::Coordinates::Zero();  // reference - GP mean at point 0, mm / deg
  bool prediction_valid = false;

  // Reference generation and MPC.
  clik::ClikStatus clik_status = clik::ClikStatus::kNotStarted;
  double clik_max_position_error_m = 0.0;
  int clik_locked_joints = 0;  // most joints the horizon held at their reference limits
  robot::JointVector q_ref_rad = robot::JointVector::Zero();  // horizon point 0
  robot::JointVector qd_ref_rad_s = robot::JointVector::Zero();
  mpc::SolveStatus mpc_status = mpc::SolveStatus::kInvalidInput;  // as the supervisor saw it
  bool mpc_status_injected = false;  // overridden by Controller::inject_mpc_iteration_cap
  int mpc_iterations = 0;            // worst joint's Newton iterations
  robot::JointVector qdd_command_rad_s2 = robot::JointVector::Zero();
  robot::JointVector disturbance_rad_s2 = robot::JointVector::Zero();

  // Output.
  robot::JointVector torque_Nm = robot::JointVector::Zero();
  bool torque_clipped = false;
  bool drives_enabled = false;
  bool command_written = false;

  std::int64_t stage_ns[kStageCount] = {};
  std::int64_t total_ns = 0;
};

}  // namespace needle::control
