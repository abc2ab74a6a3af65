#pragma once
// The needle-insertion controller: one statically allocated object (all state, GP windows,
// horizon buffers), one step() per Ts:
//
//   read + validate (joints, tracker samples, bus health)
//   -> GP update (each new tracker sample) -> GP predict at the horizon times
//   -> bumpless smoothing of posterior jumps (prediction_smoother.hpp)
//   -> predicted target motion in SI (or, reactive baseline, the last measurement held)
//   -> path window (advance / hold / reverse as the supervisor decided last cycle)
//   -> CLIK over the horizon -> tracking MPC (u = qdd)
//   -> input-output linearisation tau = M(q) u + C(q, qd) qd + g(q) + rotor inertia + friction
//      with the controller's model (Med 7 CAD set), torque limits
//   -> supervisor -> write.
//
// Actuation delay: on a CiA 402 bus the torque computed from the feedback of SYNC k acts from
// SYNC k+1 on. With actuation_delay_cycles = 1 the controller plans from the state predicted at
// SYNC k+1 (integrator chain with the acceleration commanded last cycle) and its horizon starts
// there; the linearisation uses that predicted state too.
//
// No heap, no exceptions, no system calls: the I/O goes through ControllerIo, the optional stage
// timing through StageClock (both supplied by the host).
#include <cstdint>

#include "firmware/clik/clik_horizon.hpp"
#include "firmware/control/controller_config.hpp"
#include "firmware/control/controller_cycle.hpp"
#include "firmware/control/controller_io.hpp"
#include "firmware/control/outlier_gate.hpp"
#include "firmware/control/path_progress.hpp"
#include "firmware/control/prediction_smoother.hpp"
#include "firmware/control/supervisor.hpp"
#include "firmware/control/telemetry.hpp"
#include "firmware/gp/band_calibration.hpp"
#include "firmware/gp/innovation_calibration.hpp"
#include "firmware/gp/motion_predictor.hpp"
#include "firmware/mpc/tracking_mpc.hpp"

namespace needle::control {

// At most this many tracker samples are taken per cycle (60 Hz gives 0 or 1; the rest waits).
inline constexpr int kMaxTrackerSamplesPerCycle = 4;

class Controller {
 public:
  Controller();

  // Validates and takes the configuration; resets every state (GP windows, MPC warm start,
  // supervisor, path position). On error the controller stays unconfigured and step() only
  // writes a disabled command.
  ConfigError configure(const ControllerConfig& config);
  bool configured() const { return configured_; }

  // One control cycle; now_s is the controller's clock at this cycle's measurement (k Ts).
  void step(double now_s, ControllerIo& io, StageClock* clock = nullptr);

  // Operator request: retract (honoured by the supervisor in insertion or hold).
  void request_retract() { retract_requested_ = true; }

  // Fault-injection hook (fault tests, field diagnostics): the next `cycles` MPC solves are
  // reported to the supervisor as having hit their iteration cap. The input is kept (a capped
  // solve returns its best input-feasible iterate), so only the supervision is exercised.
  void inject_mpc_iteration_cap(std::uint32_t cycles) { injected_cap_cycles_ = cycles; }
  // The host's timer: the cycle before this step() finished after its deadline (real time).
  void report_deadline_miss() { deadline_missed_ = true; }

  const Telemetry& telemetry() const { return telemetry_; }
  const Supervisor& supervisor() const { return supervisor_; }
  const gp::MotionPredictor& predictor() const { return predictor_; }
  const clik::HorizonReference& reference() const { return reference_; }
  const gp::HorizonPrediction& prediction() const { return prediction_; }
  const ControllerConfig& config() const { return config_; }

 private:
  // The stages of step(), in order; each hands its results on in the cycle's values.
  void sense_joints(ControllerIo& io, ControllerCycle& c);  // read, validate, disturbance observer
  void read_tracker(double now_s, ControllerIo& io);        // tracker samples into the GP windows
  void predict(double now_s, ControllerCycle& c);           // planned state, GP horizon, motion
  void update_band(const ControllerCycle& c);               // 150 ms std and calibrated band
  void generate_reference(ControllerCycle& c);              // CLIK over the horizon
  void solve(ControllerCycle& c);                           // tracking MPC
  void linearise(ControllerCycle& c);                       // torque from u, limits
  void supervise(ControllerCycle& c);                       // supervisor inputs and step
  void actuate(ControllerIo& io, ControllerCycle& c);       // the command written
  void record(const ControllerCycle& c);                    // telemetry (controller_record.cpp)
  void carry_over(const ControllerCycle& c);                // what the next cycle starts from
  void fallback_reference(const robot::JointVector& q_rad);
  static void drive_supervision_inputs(const JointMeasurements& m, SupervisorInputs& in);

  ControllerConfig config_{};
  const robot::DynamicsParameters* model_ = nullptr;
  bool configured_ = false;

  gp::MotionPredictor predictor_;
  gp::HorizonPrediction prediction_{};  // smoothed (what CLIK follows)
  PredictionSmoother smoother_;
  clik::HorizonGenerator generator_;
  mpc::TrackingMpc mpc_;
  Supervisor supervisor_;
  PathProgress progress_;
  OutlierGate gate_;

  clik::PathWindow window_{};
  clik::PredictedTargetMotion motion_{};
  clik::HorizonReference reference_{};
  clik::HorizonDiagnostics diagnostics_{};
  mpc::ReferenceStates xr_{};
  mpc::ReferenceInputs ur_{};
  Telemetry telemetry_{};

  // Carried from one cycle to the next.
  PathMotion path_motion_ = PathMotion::kHold;
  bool follow_prediction_ = false;
  double motion_blend_ = 0.0;
  bool retract_requested_ = false;
  bool have_measurement_ = false;  // last_q_/last_qd_ hold a valid measurement
  robot::JointVector last_q_rad_ = robot::JointVector::Zero();
  robot::JointVector last_qd_rad_s_ = robot::JointVector::Zero();
  robot::JointVector last_qdd_command_ = robot::JointVector::Zero();  // u of the last cycle
  robot::JointVector applied_qdd_[2] = {
      robot::JointVector::Zero(), robot::JointVector::Zero()};  // linearised qdd, newest first
  bool applied_valid_[2] = {false, false};
  robot::JointVector disturbance_ = robot::JointVector::Zero();
  std::uint32_t missing_feedback_ = 0;
  std::uint32_t tracking_age_ = 0;
  bool have_sample_ = false;
  gp::Coordinates last_measurement_ = gp::Coordinates::Zero();
  bool have_clock_offset_ = false;
  double clock_offset_s_ = 0.0;  // tracker clock - controller clock
  bool have_previous_reference_ = false;
  clik::CartesianReference previous_reference_{};  // point 0 of the last horizon
  std::size_t previous_path_index_ = 0;
  std::uint64_t cycle_ = 0;
  std::uint32_t injected_cap_cycles_ = 0;
  bool deadline_missed_ = false;
  // Latent std of the 150 ms prediction and the cycles since it was computed (see step()).
  static constexpr std::uint32_t kMaxVarianceAgeCycles = 2;
  gp::Coordinates prediction_150ms_std_ = gp::Coordinates::Zero();
  std::uint32_t variance_age_cycles_ = kMaxVarianceAgeCycles;
  // The band shown to the physician: the 150 ms predictive sd (noise included) scaled by the
  // errors of the predictions whose target time has passed (band_calibration.hpp).
  gp::BandCalibration band_;
  gp::Coordinates prediction_150ms_band_sd_ = gp::Coordinates::Zero();
  // How much wider than the model's sd the innovations of accepted samples have been: divides
  // the innovations both gates see (innovation_calibration.hpp).
  gp::InnovationCalibration innovation_scale_;
};

// The firmware's controller instance (static storage, ~1 MB: the GP windows).
Controller& controller_instance();

}  // namespace needle::control
