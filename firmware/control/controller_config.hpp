#pragma once
// Everything the controller is configured with before the intervention (offline products:
// planned path, GP hyperparameters, tuning). The path itself stays where the host loaded it
// (flash on a target): the controller only keeps a pointer to the read-only samples.
#include <cstddef>

#include "firmware/clik/clik_parameters.hpp"
#include "firmware/clik/clik_types.hpp"
#include "firmware/control/supervisor.hpp"
#include "firmware/gp/band_calibration.hpp"
#include "firmware/gp/innovation_calibration.hpp"
#include "firmware/gp/motion_predictor.hpp"
#include "firmware/mpc/tracking_mpc.hpp"
#include "firmware/robot/dynamics_parameters.hpp"

namespace needle::control {

struct ControllerConfig {
  // Planned path (kSamplePeriod_s apart): approach, dwell at entry, insertion, dwell at goal.
  const clik::PathSample* path = nullptr;
  std::size_t path_samples = 0;
  std::size_t insertion_start_index =
      0;                                // first feed sample: the approach (and dwell) is done here
  std::size_t insertion_end_index = 0;  // first sample at the goal: the insertion is done here

  clik::ClikParameters clik;            // goal_position_m, flange_to_tool, limits
  gp::MotionPredictorConfig predictor;  // hyperparameters, p_goal in the tracker (= base) frame
  SupervisorConfig supervisor;

  // The controller's dynamics model for the input-output linearisation (not the plant's).
  const robot::DynamicsParameters* model = nullptr;  // nullptr: robot::med7_cad_parameters()

  // Cycles between a measurement and the start of the torque computed from it: 0 when the torque
  // acts at once, 1 on a CiA 402 bus (the command answering SYNC k takes effect at SYNC k+1).
  // The controller then plans from the state predicted at the start of actuation. It must match
  // the actuators: one cycle off, the loop limit-cycles with the commanded accelerations on their
  // bounds (firmware/target/timing/README.md, the hold workload's plant).
  int actuation_delay_cycles = 1;
  // Tracker measurement latency: a sample stamped t describes the target at t (not at arrival).
  double tracker_latency_s = 0.015;
  // Reactive baseline: the reference follows the last measured target pose held over the
  // horizon (zero velocity) instead of the GP prediction. The GP still runs (same supervisor).
  bool reactive = false;
  // The predicted motion is faded in/out over this time when the supervisor starts/stops
  // following it (no reference step of a breathing amplitude).
  double motion_blend_s = 1.0;
  // Time constant over which each GP posterior update (a jump at every tracker sample) fades
  // into the reference, so the reference stays continuous (prediction_smoother.hpp); 0: off.
  double reference_smoothing_s = 0.03;
  // Disturbance observer on the joint accelerations (model error of the linearisation):
  // d <- d + gain (qdd_measured - qdd_commanded - d) per cycle; 0 switches it off.
  double disturbance_observer_gain = 0.0;
  double max_disturbance_rad_s2 = 50.0;
  // Innovation gate (outlier_gate.hpp): a sample farther than this many predictive standard
  // deviations (position axes) from the GP's prediction never enters the window; 0 switches the
  // gate off. 8: a false rejection of a sample that fits the model has odds below 1e-14, a 5 mm
  // spike against ~0.2 mm of predictive std is 25 sigma (12.5 with the widest calibrated sd,
  // `innovation` below).
  double tracker_outlier_gate_sigma = 8.0;
  // The physician's band: the 150 ms predictive variance scaled by the errors already known
  // (band_calibration.hpp; the defaults were chosen on the real traces, firmware/gp/README.md).
  gp::BandCalibrationConfig band;
  // The innovation gates (this outlier gate and the supervisor's innovation strikes) judge a
  // sample against the model's sd widened by the innovations already seen, by at most 2
  // (innovation_calibration.hpp): on real breathing the model's sd is too narrow.
  gp::InnovationCalibrationConfig innovation;
  // Consecutive cycles without complete joint feedback before the supervisor is told the
  // drives are lost (until then the state is predicted from the last one).
  int max_missing_feedback_cycles = 3;
  // The MPC's per-joint QP solver (firmware/mpc/README.md, Solver): the default, or the
  // fast-gradient method with its a-priori iteration count (input box only: a solution that
  // leaves a state row is reported as kStateRowsViolated and the supervisor holds).
  mpc::MpcSolver mpc_solver = mpc::MpcSolver::kNewton;
};

enum class ConfigError {
  kNone,
  kNoPath,
  kPathIndices,
  kClikParameters,
  kPredictor,
  kModel,
  kDelay,
  kTuning,
  kMpcSolver,
};
const char* describe(ConfigError error);

}  // namespace needle::control
