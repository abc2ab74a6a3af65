#include "sim_host/nodes/drive_plant.hpp"

#include <cmath>

namespace needle::sim {

DecoupledJointPlant::DecoupledJointPlant() { brake_.fill(true); }

DecoupledJointPlant::DecoupledJointPlant(const std::array<Joint, kJoints>& joints)
    : joints_(joints) {
  brake_.fill(true);
}

void DecoupledJointPlant::apply_torque(int joint, double torque_Nm) {
  torque_[static_cast<std::size_t>(joint)] = torque_Nm;
}

void DecoupledJointPlant::set_brake(int joint, bool engaged) {
  brake_[static_cast<std::size_t>(joint)] = engaged;
}

JointMeasurement DecoupledJointPlant::read(int joint) const {
  const auto j = static_cast<std::size_t>(joint);
  return {position_[j], velocity_[j], brake_[j] ? 0.0 : torque_[j]};
}

void DecoupledJointPlant::set_state(int joint, double position_rad, double velocity_rad_s) {
  position_[static_cast<std::size_t>(joint)] = position_rad;
  velocity_[static_cast<std::size_t>(joint)] = velocity_rad_s;
}

void DecoupledJointPlant::advance(double dt_s) {
  for (std::size_t j = 0; j < static_cast<std::size_t>(kJoints); ++j) {
    if (brake_[j]) {
      velocity_[j] = 0.0;
      continue;
    }
    const double inertia = joints_[j].inertia_kg_m2, damping = joints_[j].viscous_Nm_s_rad;
    // Exact solution of J v' = tau - b v over dt for constant tau.
    const double v_inf = torque_[j] / damping;
    const double decay = std::exp(-damping / inertia * dt_s);
    const double v0 = velocity_[j];
    position_[j] += v_inf * dt_s + (v0 - v_inf) * inertia / damping * (1.0 - decay);
    velocity_[j] = v_inf + (v0 - v_inf) * decay;
  }
}

}  // namespace needle::sim
