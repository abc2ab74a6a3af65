#pragma once
// Joint friction: viscous + smoothed Coulomb, tau_f = Fv qd + Fs tanh(qd / v_s) (per joint).
// tanh keeps the model smooth through qd = 0 (slope Fv + Fs / v_s there) so an integrator and a
// gradient-based optimiser can use it; it reaches 99.9 % of Fs at |qd| = 3.8 v_s.
#include "firmware/robot/dynamics_parameters.hpp"
#include "firmware/robot/types.hpp"

namespace needle::robot {

JointVector friction_torque(const DynamicsParameters& parameters, const JointVector& qd_rad_s);

}  // namespace needle::robot
