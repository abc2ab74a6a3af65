// The fast-gradient solver as the controller runs it (TrackingMpc with MpcSolver::kFastGradient,
// solve_joint_fgm in firmware/mpc/fast_gradient.hpp) against the exact QP solver's closed loops
// (tests/data/mpc_oracle_lbr.json: DAQP, cross-checked with cvxopt), warm-started along each run
// as in the controller. What its a-priori count certifies, and what is asserted here:
//  - every solve runs exactly generated::kFgmCertifiedIterations[joint] gradient steps;
//  - a solve reported as meeting the state rows (kConverged) is feasible for the oracle's QP (the
//    firmware's rows are the oracle's plus the braking rows) and within eps = kFgmSuboptimality of
//    the box optimum, which is <= the oracle's optimum V*: 0 <= V(U) - V* <= eps, V evaluated by
//    the oracle's conventions (simulated_objective, not the firmware's condensing);
//  - hence (V is mu-strongly convex, mu = lambda_min(H)) |U - U*| <= sqrt(2 eps / mu), so the
//    first input is within that of the oracle's;
//  - a solve reported as kStateRowsViolated really leaves a row of the firmware's QP (checked on
//    the independently built dense QP with the braking rows and the documented softening), and a
//    solve reported as kConverged meets them all.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "firmware/mpc/tracking_mpc.hpp"
#include "tests/mpc/dense_qp_reference.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"
#include "tests/mpc/oracle_joint_limits.hpp"

#ifndef NEEDLE_MPC_FGM_ORACLE_STRIDE
#define NEEDLE_MPC_FGM_ORACLE_STRIDE 1
#endif

namespace needle::mpc::test {
namespace {

// Rounding of V (terms up to ~1e6, evaluated here and in the oracle to ~1e-16 relative each) and
// the oracle's own accuracy: V* is known to this, not better. Measured gaps reach -9.5e-13 V*.
double oracle_slack(double v_star) { return 2e-12 * std::fabs(v_star) + 1e-12; }

// Worst (G U - h) of U on joint j's QP as the firmware builds it (braking rows, softening),
// written independently of the firmware (dense_qp_reference.hpp).
double worst_row_excess(const OracleData& data, const OracleStep& st, int j,
                        const HorizonInputs& u) {
  const JointLimits limits = oracle_joint_limits(data, j);
  bool softened = false;
  const JointLimits used =
      soften_for_braking(TrackingWeights{}, st.x(j), st.x(kJoints + j), limits, softened);
  const DenseQp qp = build_dense_qp(TrackingWeights{}, st.x(j), st.x(kJoints + j), st.xr.col(j),
                                    st.xr.col(kJoints + j), st.ur.col(j), used);
  const Eigen::VectorXd u_dense = u;
  const Eigen::VectorXd excess = qp.constraint_matrix * u_dense - qp.constraint_bound;
  // The first 2N rows are the input box (always met by the projection); the state rows follow.
  return excess.tail(excess.size() - 2 * kHorizon).maxCoeff();
}

TEST(MpcFgmOracle, CertifiedCountMeetsTheExactOptimumWhereTheRowsHold) {
  const OracleData& data = oracle();
  ASSERT_EQ(data.scenarios.size(), 3u);
  const double eps = generated::kFgmSuboptimality;
  const double input_radius = std::sqrt(2.0 * eps / generated::kHessianStrongConvexity);
  int total_converged = 0, total_violated = 0;
  for (const OracleScenario& sc : data.scenarios) {
    TrackingMpc mpc;
    mpc.set_solver(MpcSolver::kFastGradient);
    ASSERT_EQ(mpc.solver(), MpcSolver::kFastGradient);
    int converged = 0, violated = 0, violated_without_active_oracle_row = 0;
    double worst_gap = -INFINITY, worst_gap_v_star = 0.0, lowest_relative_gap = INFINITY,
           worst_du = 0.0, worst_du_ratio = 0.0;
    int worst_gap_k = -1;
    for (std::size_t s = 0; s < sc.steps.size(); s += NEEDLE_MPC_FGM_ORACLE_STRIDE) {
      const OracleStep& st = sc.steps[s];
      const MpcStep out = mpc.step(st.x, st.xr, st.ur);
      ASSERT_NE(out.status, SolveStatus::kInvalidInput) << sc.name << " k=" << st.k;
      EXPECT_NE(out.status, SolveStatus::kIterationCap);
      for (int j = 0; j < kJoints; ++j) {
        const JointSolution& sol = mpc.last_solution(j);
        const JointReport& report = out.joints[static_cast<std::size_t>(j)];
        EXPECT_EQ(sol.newton_iterations, generated::kFgmCertifiedIterations[j])
            << sc.name << " k=" << st.k;
        EXPECT_LE(sol.inputs.cwiseAbs().maxCoeff(), data.qdd_max(j) * (1 + 1e-15));
        const double excess = worst_row_excess(data, st, j, sol.inputs);
        if (report.status == SolveStatus::kStateRowsViolated) {
          ++violated;
          EXPECT_GT(excess, generated::kPrimalTolerance * 0.5)
              << sc.name << " k=" << st.k << " joint " << j;
          const auto js = static_cast<std::size_t>(j);
          violated_without_active_oracle_row += st.n_active_q[js] + st.n_active_qd[js] == 0;
          continue;
        }
        ASSERT_TRUE(report.status == SolveStatus::kConverged ||
                    report.status == SolveStatus::kStateConstraintsSoftened)
            << sc.name << " k=" << st.k << " joint " << j;
        EXPECT_LE(excess, 2.0 * generated::kPrimalTolerance)
            << sc.name << " k=" << st.k << " joint " << j;
        if (report.status != SolveStatus::kConverged)
          continue;  // softened: another QP than the oracle's
        ++converged;
        const double v = simulated_objective(st.x(j), st.x(kJoints + j), st.xr.col(j),
                                             st.xr.col(kJoints + j), st.ur.col(j), sol.inputs);
        const double v_star = st.objective(j);
        const double gap = v - v_star;
        EXPECT_LE(gap, eps + oracle_slack(v_star)) << sc.name << " k=" << st.k << " joint " << j;
        EXPECT_GE(gap, -oracle_slack(v_star)) << sc.name << " k=" << st.k << " joint " << j;
        const double du = std::fabs(out.input(j) - st.u0(j));
        EXPECT_LE(du, input_radius * (1.0 + 1e-3)) << sc.name << " k=" << st.k << " joint " << j;
        lowest_relative_gap =
            std::fmin(lowest_relative_gap, gap / std::fmax(std::fabs(v_star), 1.0));
        if (gap > worst_gap) {
          worst_gap = gap;
          worst_gap_v_star = v_star;
          worst_gap_k = st.k;
        }
        worst_du = std::fmax(worst_du, du);
        worst_du_ratio = std::fmax(worst_du_ratio, du / input_radius);
      }
    }
    std::printf(
        "%s: %d joint solves meet the rows (worst V - V* %.2e at k = %d, V* = %.3e, certified "
        "%.1e; worst "
        "|u0 - u0*| %.2e rad/s^2 = %.2e of the certified %.2e; lowest (V - V*) / max(V*, 1) %.1e), "
        "%d leave a "
        "row (%d where the oracle has no active state row)\n",
        sc.name.c_str(), converged, worst_gap, worst_gap_k, worst_gap_v_star, eps, worst_du,
        worst_du_ratio, input_radius, lowest_relative_gap, violated,
        violated_without_active_oracle_row);
    total_converged += converged;
    total_violated += violated;
  }
  EXPECT_GT(total_converged, 5000 / NEEDLE_MPC_FGM_ORACLE_STRIDE);  // 6 014 of 6 300 on the host
  // The near-limit scenario brakes onto a position limit: the box optimum leaves the rows there,
  // and the solver must say so.
  EXPECT_GT(total_violated, 0);
}

TEST(MpcFgmOracle, SolverChoiceIsValidatedAndResetsTheWarmStart) {
  TrackingMpc mpc;
  EXPECT_EQ(mpc.solver(), MpcSolver::kNewton);
  mpc.set_solver(static_cast<MpcSolver>(7));
  EXPECT_EQ(mpc.solver(), MpcSolver::kNewton) << "an invalid value must not be taken";
  EXPECT_FALSE(is_valid(static_cast<MpcSolver>(7)));
  // The default solver and the FGM agree on an unconstrained step to the FGM's certified radius.
  const OracleStep& st = oracle().scenarios[1].steps[10];  // breathing: no active row
  const MpcStep newton = mpc.step(st.x, st.xr, st.ur);
  mpc.set_solver(MpcSolver::kFastGradient);
  const MpcStep fgm = mpc.step(st.x, st.xr, st.ur);
  ASSERT_EQ(newton.status, SolveStatus::kConverged);
  ASSERT_EQ(fgm.status, SolveStatus::kConverged);
  const double radius =
      std::sqrt(2.0 * generated::kFgmSuboptimality / generated::kHessianStrongConvexity);
  EXPECT_LE((newton.input - fgm.input).cwiseAbs().maxCoeff(), radius);
  EXPECT_EQ(fgm.max_newton_iterations, generated::kFgmCertifiedIterationsMax);
}

}  // namespace
}  // namespace needle::mpc::test
