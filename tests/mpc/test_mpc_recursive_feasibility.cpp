// The terminal braking rows (firmware/mpc/README.md, "Terminal braking set"): the terminal set is
// invariant under the braking input, so from every state the previous solution admitted, the
// shifted solution (its tail plus one braking input) stays feasible, and the closed loop never
// leaves the position limits, also when it runs at full speed towards them. Limits and rows come
// from the oracle file and the README's rule (tests/mpc/dense_qp_reference.hpp), not from the
// generated header.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "firmware/mpc/tracking_mpc.hpp"
#include "tests/mpc/dense_qp_reference.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"
#include "tests/mpc/oracle_joint_limits.hpp"

namespace needle::mpc::test {
namespace {

constexpr double kTs = kSamplePeriod_s;
#if defined(NEEDLE_MPC_FEASIBILITY_DIVISOR)
constexpr int kDivisor = NEEDLE_MPC_FEASIBILITY_DIVISOR;  // cross builds under qemu (CMake)
#else
constexpr int kDivisor = 1;
#endif
constexpr int kTerminalStates = 200000 / kDivisor;
constexpr int kChains = 1500 / kDivisor;

JointLimits joint_limits(int joint) { return oracle_joint_limits(oracle(), joint); }

// Largest violation of the stage limits and braking rows by a state taken as x_N.
double terminal_violation(const JointLimits& l, double q, double qd) {
  double v = std::fmax(std::fabs(q) - l.position_limit_rad(0),
                       std::fabs(qd) - l.velocity_limit_rad_per_s(0));
  for (Eigen::Index e = 0; e < l.braking_lookahead_s.size(); ++e)
    v = std::fmax(v, std::fabs(q + l.braking_lookahead_s(e) * qd) - l.braking_limit_rad(e));
  return v;
}

// The braking input of the invariance proof: full braking, an exact stop once |qd| <= a Ts.
double braking_input(double qd, double a) { return std::clamp(-qd / kTs, -a, a); }

TEST(MpcTerminalSet, InvariantUnderTheBrakingInput) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int inside = 0;
  for (int c = 0; c < kTerminalStates; ++c) {
    const int joint = static_cast<int>(rng() % kJoints);
    const JointLimits l = joint_limits(joint);
    double q = l.position_limit_rad(0) * unit(rng), qd = l.velocity_limit_rad_per_s(0) * unit(rng);
    if (terminal_violation(l, q, qd) > 0.0) continue;
    ++inside;
    // Until rest (at most 60 steps from the velocity limit), every state stays in the set. The
    // exact stop leaves a rounding residue where the compiler contracts to FMA (aarch64).
    for (int k = 0; k < 80 && std::fabs(qd) > 1e-12; ++k) {
      const double u = braking_input(qd, l.input_limit);
      q += kTs * qd + 0.5 * kTs * kTs * u;
      qd += kTs * u;
      ASSERT_LE(terminal_violation(l, q, qd), 1e-12) << "joint " << joint << " step " << k;
    }
    EXPECT_LE(std::fabs(qd), 1e-12);
  }
  EXPECT_GT(inside, kTerminalStates / 4);
}

TEST(MpcTerminalSet, ShiftedSolutionStaysFeasibleFromEveryAdmittedState) {
  const OracleData& data = oracle();
  const TrackingWeights weights;
  std::mt19937_64 rng(20261216);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int admitted = 0, not_admitted = 0, chains = 0;
  double worst_shift_violation = 0.0;
  for (int c = 0; c < kChains && !::testing::Test::HasFailure(); ++c) {
    const int joint = static_cast<int>(rng() % kJoints);
    const double q_max = data.q_max(joint), qd_max = data.qd_max(joint);
    // Half anywhere inside the limits, half within 10 % of a position limit, any velocity.
    double q = (c % 2 == 0) ? q_max * unit(rng)
                            : std::copysign(q_max * (0.9 + 0.1 * std::fabs(unit(rng))), unit(rng));
    double qd = qd_max * unit(rng);
    // A target up to 20 % beyond a limit, approached over the chain (the position rows bind).
    const double target = 1.2 * q_max * unit(rng);
    HorizonPoints q_ref = HorizonPoints::Constant(target), qd_ref = HorizonPoints::Zero();
    const HorizonInputs u_ref = HorizonInputs::Zero();
    const JointLimits limits = joint_limits(joint);
    JointWarmStart warm;
    JointSolution sol;
    for (int step = 0; step < 12; ++step) {
      const JointProblem p = build_joint_problem(joint, q, qd, q_ref, qd_ref, u_ref);
      solve_joint(p, warm, sol);
      if (step == 0 && p.softened) {
        ++not_admitted;  // x_0 cannot meet the limits and the terminal set: not a state the MPC
                         // admits
        break;
      }
      // Once admitted, every later state must be admitted again and solved to certification.
      ASSERT_EQ(sol.status, SolveStatus::kConverged)
          << "joint " << joint << " step " << step << " q " << q << " qd " << qd;
      ++admitted;
      // The shifted solution: tail of U, then the braking input at the predicted x_N.
      double qn = q, qdn = qd;
      for (int k = 0; k < kHorizon; ++k) {
        qn += kTs * qdn + 0.5 * kTs * kTs * sol.inputs(k);
        qdn += kTs * sol.inputs(k);
      }
      Eigen::VectorXd shifted(kHorizon);
      shifted.head(kHorizon - 1) = sol.inputs.tail(kHorizon - 1);
      shifted(kHorizon - 1) = braking_input(qdn, limits.input_limit);
      const double u0 = sol.inputs(0);
      q += kTs * qd + 0.5 * kTs * kTs * u0;
      qd += kTs * u0;
      const DenseQp next = build_dense_qp(weights, q, qd, q_ref, qd_ref, u_ref, limits);
      const double violation =
          (next.constraint_matrix * shifted - next.constraint_bound).maxCoeff();
      worst_shift_violation = std::fmax(worst_shift_violation, violation);
      ASSERT_LE(violation, 1e-9) << "joint " << joint << " step " << step;
      shift_into_warm_start(sol, warm);
    }
    ++chains;
  }
  std::printf(
      "%d chains: %d admitted solves, %d initial states not admitted; worst violation of the "
      "shifted "
      "solution %.3e\n",
      chains, admitted, not_admitted, worst_shift_violation);
  EXPECT_GT(admitted, 5 * kChains);
  EXPECT_GT(not_admitted, kChains / 30);  // states at speed near a limit exist and are recognised
}

// The stress workload of firmware/target/timing/kernel_timing.cpp: 7 joints from rest, 200 steps
// towards 1 rad, then 200 steps towards 0.1 rad beyond each position limit (full speed towards it).
TEST(MpcTerminalSet, FullSpeedTowardsALimitNeverPassesIt) {
  const OracleData& data = oracle();
  TrackingMpc mpc;
  JointState x = JointState::Zero();
  ReferenceStates xr = ReferenceStates::Zero();
  const ReferenceInputs ur = ReferenceInputs::Zero();
  double overshoot = -INFINITY, top_speed = 0.0;
  for (int step = 0; step < 400; ++step) {
    for (int j = 0; j < kJoints; ++j) xr.col(j).setConstant(step < 200 ? 1.0 : data.q_max(j) + 0.1);
    const MpcStep out = mpc.step(x, xr, ur);
    ASSERT_EQ(out.status, SolveStatus::kConverged) << "step " << step;
    for (int j = 0; j < kJoints; ++j) {
      x(j) += kTs * x(kJoints + j) + 0.5 * kTs * kTs * out.input(j);
      x(kJoints + j) += kTs * out.input(j);
      overshoot = std::fmax(overshoot, std::fabs(x(j)) - data.q_max(j));
      top_speed = std::fmax(top_speed, std::fabs(x(kJoints + j)) / data.qd_max(j));
    }
  }
  std::printf(
      "stress workload: largest |q| - q_max %.3e rad, top speed %.3f of the velocity limit\n",
      overshoot, top_speed);
  EXPECT_LE(overshoot, 1e-6);
  EXPECT_GT(top_speed, 0.99);  // the joints did run at full speed
}

}  // namespace
}  // namespace needle::mpc::test
