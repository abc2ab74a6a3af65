#pragma once
// The values one Controller::step() computes and hands from stage to stage (sense, predict,
// reference, solve, actuate, supervise) and finally to the telemetry (record). Lives on the
// stack of step(); nothing in it outlives the cycle.
#include <cstddef>

#include "firmware/clik/clik_types.hpp"
#include "firmware/control/controller_io.hpp"
#include "firmware/control/supervisor.hpp"
#include "firmware/gp/motion_predictor.hpp"
#include "firmware/mpc/tracking_mpc.hpp"
#include "firmware/robot/types.hpp"

namespace needle::control {

struct ControllerCycle {
  // sense: this cycle's joint measurement and bus health.
  JointMeasurements m;
  BusHealth health;
  bool joints_ok = false;               // read, complete and finite
  bool non_finite_measurement = false;  // complete but with NaN/Inf
  bool position_limit = false;
  bool velocity_limit = false;
  double following_error_rad_s = 0.0;
  // The state the plan starts from: measured, or (feedback missing) the last one propagated.
  robot::JointVector q_rad = robot::JointVector::Zero();
  robot::JointVector qd_rad_s = robot::JointVector::Zero();
  bool state_known = false;  // q_rad/qd_rad_s and tip hold a state
  robot::Pose tip{};

  // predict: the state at the start of actuation and the GP's prediction for it.
  robot::JointVector q_plan_rad = robot::JointVector::Zero();
  robot::JointVector qd_plan_rad_s = robot::JointVector::Zero();
  bool have_prediction = false;
  double prediction_target_t_s = 0.0;                          // tracker clock
  gp::Coordinates prediction_150ms = gp::Coordinates::Zero();  // before the smoother
  double blend_rate_per_s = 0.0;

  // reference: CLIK's verdict and the composed reference for the measurement time.
  clik::ClikStatus clik_status = clik::ClikStatus::kNotStarted;
  bool reference_ok = false;
  bool reference_valid = false;
  std::size_t reference_path_index = 0;
  // Set only when reference_valid && state_known.
  Eigen::Vector3d reference_position_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d reference_rotation = Eigen::Matrix3d::Identity();
  double tip_error_m = 0.0;
  double tip_error_rad = 0.0;

  // solve: the MPC's result (status as the supervisor sees it) and the input it gives.
  mpc::MpcStep solved{};
  bool mpc_status_injected = false;
  robot::JointVector u = robot::JointVector::Zero();

  // actuate: the linearised acceleration and the torque command within the limits.
  robot::JointVector qdd_linearised = robot::JointVector::Zero();
  robot::JointVector tau_Nm = robot::JointVector::Zero();
  bool torque_clipped = false;

  // supervise: the supervisor's decision and the command written.
  SupervisorOutputs out{};
  TorqueCommand command{};
};

}  // namespace needle::control
