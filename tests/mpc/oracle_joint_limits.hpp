#pragma once
// One joint's limits as the firmware's QP holds them, from the oracle file's limits
// (tests/data/mpc_oracle_lbr.json): the input box, the position and velocity rows of every stage
// and the terminal braking rows of firmware/mpc/README.md (no softening).
#include <Eigen/Core>
#include <cmath>

#include "firmware/mpc/tracking_mpc.hpp"
#include "tests/mpc/dense_qp_reference.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"

namespace needle::mpc::test {

// The longest braking look-ahead of the README's rule: max over the joints of qd_max / qdd_max.
inline double braking_c_max(const OracleData& data) {
  double c = 0.0;
  for (int j = 0; j < kJoints; ++j) c = std::fmax(c, data.qd_max(j) / data.qdd_max(j));
  return c;
}

inline JointLimits oracle_joint_limits(const OracleData& data, int joint) {
  JointLimits limits;
  limits.input_limit = data.qdd_max(joint);
  limits.position_limit_rad = Eigen::VectorXd::Constant(kHorizon, data.q_max(joint));
  limits.velocity_limit_rad_per_s = Eigen::VectorXd::Constant(kHorizon, data.qd_max(joint));
  add_braking_rows(kBrakingRows, braking_c_max(data), data.q_max(joint), data.qdd_max(joint),
                   limits);
  return limits;
}

}  // namespace needle::mpc::test
