#include "sim_host/sim/rigid_body_plant.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>
#include <string>

#include "firmware/robot/dynamics.hpp"
#include "firmware/robot/friction.hpp"
#include "firmware/robot/joint_limits.hpp"

namespace needle::sim {

using robot::JointMatrix;
using robot::JointVector;

RigidBodyPlantConfig::RigidBodyPlantConfig() {
  for (int j = 0; j < kJoints; ++j)
    torque_limit_Nm(j) = robot::lbr_med7::kTorqueLimit_Nm[static_cast<std::size_t>(j)];
}

double quantise_to_encoder(double q_rad, std::uint32_t counts_per_rev) {
  const double counts_per_rad = static_cast<double>(counts_per_rev) / (2.0 * robot::kPi);
  return std::round(q_rad * counts_per_rad) / counts_per_rad;
}

RigidBodyPlant::RigidBodyPlant(const robot::DynamicsParameters& parameters,
                               RigidBodyPlantConfig config)
    : parameters_(parameters), config_(config), rng_(config.seed) {
  if (!robot::is_physically_consistent(parameters_)) {
    throw std::invalid_argument(std::string("rigid-body plant: parameter set '") +
                                parameters_.name + "' is not physically consistent");
  }
  if (!(config_.integration_step_s > 0.0 && config_.integration_step_s <= 0.001)) {
    throw std::invalid_argument(
        "rigid-body plant: integration_step_s must be in (0, 1 ms] (>= 1 kHz)");
  }
  if (config_.encoder_counts_per_rev < 16)
    throw std::invalid_argument("rigid-body plant: encoder_counts_per_rev must be >= 16");
  if (!(config_.torque_sensor_noise_sd_Nm >= 0.0))
    throw std::invalid_argument("rigid-body plant: torque sensor noise must be >= 0");
  for (int j = 0; j < kJoints; ++j) {
    if (!(config_.torque_limit_Nm(j) > 0.0) || !std::isfinite(config_.torque_limit_Nm(j))) {
      throw std::invalid_argument("rigid-body plant: torque limits must be finite and > 0");
    }
  }
  brake_.fill(true);
  set_state(PlantState{});
}

void RigidBodyPlant::apply_torque(int joint, double torque_Nm) {
  if (joint < 0 || joint >= kJoints) return;
  commanded_Nm_(joint) = torque_Nm;
  if (!std::isfinite(torque_Nm)) {  // never act on a NaN: the motor gets no current
    ++rejected_;
    applied_Nm_(joint) = 0.0;
    return;
  }
  const double limit = config_.torque_limit_Nm(joint);
  if (std::fabs(torque_Nm) > limit) ++saturated_;
  applied_Nm_(joint) = std::fmax(-limit, std::fmin(limit, torque_Nm));
}

void RigidBodyPlant::set_brake(int joint, bool engaged) {
  if (joint < 0 || joint >= kJoints) return;
  const auto j = static_cast<std::size_t>(joint);
  if (engaged && !brake_[j]) state_.qd_rad_s(joint) = 0.0;  // ideal brake: stops the joint at once
  brake_[j] = engaged;
}

JointVector RigidBodyPlant::acceleration(const PlantState& s) const {
  bool all_braked = true;
  for (bool b : brake_) all_braked = all_braked && b;
  if (all_braked) return JointVector::Zero();  // held arm: nothing to solve
  JointMatrix m = robot::mass_matrix_with_rotors(parameters_, s.q_rad);
  JointVector rhs = applied_Nm_ - robot::bias_torque(parameters_, s.q_rad, s.qd_rad_s) -
                    robot::friction_torque(parameters_, s.qd_rad_s);
  // A braked joint is a constraint qdd_b = 0: its row and column become the identity, so the
  // free joints solve M_ff qdd_f = rhs_f (M stays positive definite).
  for (int j = 0; j < kJoints; ++j) {
    if (!brake_[static_cast<std::size_t>(j)]) continue;
    m.row(j).setZero();
    m.col(j).setZero();
    m(j, j) = 1.0;
    rhs(j) = 0.0;
  }
  return m.llt().solve(rhs);
}

void RigidBodyPlant::advance(double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return;
  const int steps = static_cast<int>(std::ceil(dt_s / config_.integration_step_s - 1e-9));
  const double h = dt_s / steps;
  for (int i = 0; i < steps; ++i) {
    // Classic RK4 on x = (q, qd); braked joints have qd = 0 and qdd = 0 throughout.
    const PlantState s0 = state_;
    const JointVector k1v = s0.qd_rad_s, k1a = acceleration(s0);
    const PlantState s1{s0.q_rad + 0.5 * h * k1v, s0.qd_rad_s + 0.5 * h * k1a};
    const JointVector k2v = s1.qd_rad_s, k2a = acceleration(s1);
    const PlantState s2{s0.q_rad + 0.5 * h * k2v, s0.qd_rad_s + 0.5 * h * k2a};
    const JointVector k3v = s2.qd_rad_s, k3a = acceleration(s2);
    const PlantState s3{s0.q_rad + h * k3v, s0.qd_rad_s + h * k3a};
    const JointVector k4v = s3.qd_rad_s, k4a = acceleration(s3);
    state_.q_rad = s0.q_rad + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    state_.qd_rad_s = s0.qd_rad_s + h / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a);
    ++substeps_;
  }
  time_s_ += dt_s;
  update_measurements(dt_s);
  if (observer_) observer_(*this);
}

void RigidBodyPlant::update_measurements(double dt_s) {
  qdd_ = acceleration(state_);
  link_torque_Nm_ = robot::inverse_dynamics(parameters_, state_.q_rad, state_.qd_rad_s, qdd_);
  JointVector encoder;
  for (int j = 0; j < kJoints; ++j)
    encoder(j) = quantise_to_encoder(state_.q_rad(j), config_.encoder_counts_per_rev);
  velocity_measured_ = config_.velocity_from_encoder && dt_s > 0.0
                           ? JointVector((encoder - encoder_rad_) / dt_s)
                           : state_.qd_rad_s;
  encoder_rad_ = encoder;
  torque_measured_ = link_torque_Nm_;
  if (config_.torque_sensor_noise_sd_Nm > 0.0) {
    for (int j = 0; j < kJoints; ++j)
      torque_measured_(j) += config_.torque_sensor_noise_sd_Nm * normal_(rng_);
  }
}

void RigidBodyPlant::set_state(const PlantState& state) {
  state_ = state;
  for (int j = 0; j < kJoints; ++j) {
    if (brake_[static_cast<std::size_t>(j)]) state_.qd_rad_s(j) = 0.0;
  }
  for (int j = 0; j < kJoints; ++j)
    encoder_rad_(j) = quantise_to_encoder(state_.q_rad(j), config_.encoder_counts_per_rev);
  update_measurements(0.0);
}

JointMeasurement RigidBodyPlant::read(int joint) const {
  if (joint < 0 || joint >= kJoints) return {};
  return {encoder_rad_(joint), velocity_measured_(joint), torque_measured_(joint)};
}

double RigidBodyPlant::total_energy_J() const {
  const JointMatrix m = robot::mass_matrix_with_rotors(parameters_, state_.q_rad);
  return 0.5 * state_.qd_rad_s.dot(m * state_.qd_rad_s) +
         robot::potential_energy_J(parameters_, state_.q_rad);
}

}  // namespace needle::sim
