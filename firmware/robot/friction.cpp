#include "firmware/robot/friction.hpp"

#include <cmath>

namespace needle::robot {

JointVector friction_torque(const DynamicsParameters& parameters, const JointVector& qd_rad_s) {
  const FrictionParameters& f = parameters.friction;
  JointVector tau_Nm;
  for (int j = 0; j < kJoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    tau_Nm(j) = f.viscous_Nm_s_rad[k] * qd_rad_s(j) +
                f.coulomb_Nm[k] * std::tanh(qd_rad_s(j) / f.coulomb_smoothing_rad_s);
  }
  return tau_Nm;
}

}  // namespace needle::robot
