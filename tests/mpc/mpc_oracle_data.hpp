#pragma once
// The exact QP solver's closed-loop runs (tests/data/mpc_oracle_lbr.json, made by DAQP and
// cross-checked with cvxopt) as plain structs, plus an independent cost / plant model written
// from the oracle's `conventions` block (not from the firmware's condensing).
#include <string>
#include <vector>

#include "firmware/mpc/tracking_mpc.hpp"

namespace needle::mpc::test {

struct OracleStep {
  int k = 0;
  JointState x;
  ReferenceStates xr;
  ReferenceInputs ur;
  JointInput u0;
  JointInput objective;
  std::array<int, kJoints> n_active_u{}, n_active_q{}, n_active_qd{};
};

struct OracleScenario {
  std::string name;
  double closed_loop_cost = 0.0;
  double max_position_violation = 0.0, max_velocity_violation = 0.0;
  std::vector<OracleStep> steps;
  JointState x0;
};

struct OracleData {
  JointInput q_max, qd_max, qdd_max;
  std::vector<OracleScenario> scenarios;  // S1_step, S2_breathing, S3_near_limit
};

// Loads the file once (it is 4 MB); fails the calling test on error.
const OracleData& oracle();

// The scenarios' references r(t) from the oracle's formulas, for closed loops past the stored
// steps.
void scenario_reference(const std::string& name, const JointState& x0, int step,
                        ReferenceStates& xr, ReferenceInputs& ur);

// Per-joint objective of an input sequence by simulating the double integrator (oracle
// conventions).
double simulated_objective(double q0, double qd0, const HorizonPoints& q_ref,
                           const HorizonPoints& qd_ref, const HorizonInputs& u_ref,
                           const HorizonInputs& inputs);

}  // namespace needle::mpc::test
