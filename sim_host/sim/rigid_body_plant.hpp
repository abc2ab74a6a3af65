#pragma once
// The simulated arm behind the seven drives: rigid-body forward dynamics of the "true" parameter
// set (LBR iiwa 7, not the controller's Med 7 model), with the drives' reflected rotor inertia,
// friction, motor torque limits and holding brakes:
//   (M(q) + diag(J_rotor)) qdd = sat(tau_motor) - C(q, qd) qd - g(q) - friction(qd)
// Braked joints are held rigidly (qd = qdd = 0; the brake takes whatever torque it must), the free
// joints move under the reduced system. The motor torque is held constant over each advance()
// (zero-order hold, as a drive's current loop does between SYNCs) and integrated with classic
// RK4 in equal substeps of at most `integration_step_s` (default 0.5 ms: 2 kHz).
//
// What the drives read back (DrivePlant::read):
//   position: the encoder, quantised to `encoder_counts_per_rev` counts per joint revolution;
//   velocity: the true joint rate, or (velocity_from_encoder) the encoder difference over the
//             last advance, as a drive without an observer computes it;
//   torque  : the joint torque sensor between gear and link, i.e. the link-side torque
//             RNE(q, qd, qdd) (gravity load included, also while braked), plus optional noise.
#include <cstdint>
#include <functional>
#include <random>

#include "firmware/robot/dynamics_parameters.hpp"
#include "firmware/robot/types.hpp"
#include "sim_host/nodes/drive_plant.hpp"

namespace needle::sim {

struct RigidBodyPlantConfig {
  double integration_step_s = 0.0005;
  // 2^21 counts per joint revolution: 3.0 us-rad, 2.4 um at the LBR's 0.8 m reach (finer than a
  // motor encoder of 2^14 counts behind the ~160:1 gear would not be; the protocol's LSB is 1
  // urad).
  std::uint32_t encoder_counts_per_rev = 1u << 21;
  bool velocity_from_encoder = false;
  double torque_sensor_noise_sd_Nm = 0.0;
  robot::JointVector torque_limit_Nm;  // motor saturation (set from lbr_med7::kTorqueLimit_Nm)
  std::uint64_t seed = 1;
  RigidBodyPlantConfig();
};

struct PlantState {
  robot::JointVector q_rad = robot::JointVector::Zero();
  robot::JointVector qd_rad_s = robot::JointVector::Zero();
};

// Encoder: the count nearest to q (round half away from zero), back in rad.
double quantise_to_encoder(double q_rad, std::uint32_t counts_per_rev);

class RigidBodyPlant final : public DrivePlant {
 public:
  // `parameters` must outlive the plant and pass robot::is_physically_consistent (checked:
  // std::invalid_argument otherwise, also for a bad config). Starts at rest at q = 0, braked.
  explicit RigidBodyPlant(const robot::DynamicsParameters& parameters,
                          RigidBodyPlantConfig config = RigidBodyPlantConfig());

  // DrivePlant
  void apply_torque(int joint, double torque_Nm) override;
  void set_brake(int joint, bool engaged) override;
  JointMeasurement read(int joint) const override;
  void advance(double dt_s) override;

  // Direct access for tests and the simulator's logs.
  void set_state(const PlantState& state);  // also resets the velocity estimate
  const PlantState& state() const { return state_; }
  double time_s() const { return time_s_; }
  // The motor torque after saturation (on a braked joint the brake takes it).
  const robot::JointVector& applied_torque_Nm() const { return applied_Nm_; }
  const robot::JointVector& commanded_torque_Nm() const { return commanded_Nm_; }
  bool brake_engaged(int joint) const { return brake_[static_cast<std::size_t>(joint)]; }
  // qdd at `state` under the current torques and brakes (what the integrator evaluates).
  robot::JointVector acceleration(const PlantState& state) const;
  // qdd at the state reached by the last advance (what the torque sensor reading uses).
  const robot::JointVector& last_acceleration() const { return qdd_; }
  // Link-side joint torque RNE(q, qd, qdd) at the current state, noise-free [Nm].
  const robot::JointVector& link_torque_Nm() const { return link_torque_Nm_; }
  // Energy of the rigid bodies and rotors: 1/2 qd' (M + diag J_rotor) qd + potential [J].
  double total_energy_J() const;
  std::uint64_t substeps() const { return substeps_; }
  std::uint64_t saturated_commands() const { return saturated_; }  // per joint and advance
  std::uint64_t rejected_commands() const { return rejected_; }    // NaN/inf torques (applied as 0)
  const robot::DynamicsParameters& parameters() const { return parameters_; }
  const RigidBodyPlantConfig& config() const { return config_; }

  // Called after every advance() with the new time and state (joint-state logging).
  using StepObserver = std::function<void(const RigidBodyPlant&)>;
  void set_step_observer(StepObserver observer) { observer_ = std::move(observer); }

 private:
  void update_measurements(double dt_s);

  const robot::DynamicsParameters& parameters_;
  RigidBodyPlantConfig config_;
  PlantState state_;
  double time_s_ = 0.0;
  robot::JointVector commanded_Nm_ = robot::JointVector::Zero();
  robot::JointVector applied_Nm_ = robot::JointVector::Zero();
  robot::JointVector qdd_ = robot::JointVector::Zero();
  robot::JointVector link_torque_Nm_ = robot::JointVector::Zero();
  robot::JointVector encoder_rad_ = robot::JointVector::Zero();
  robot::JointVector velocity_measured_ = robot::JointVector::Zero();
  robot::JointVector torque_measured_ = robot::JointVector::Zero();
  std::array<bool, kJoints> brake_{};
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uint64_t substeps_ = 0, saturated_ = 0, rejected_ = 0;
  StepObserver observer_;
};

}  // namespace needle::sim
