// Every stored step of the exact solver's closed loops (tests/data/mpc_oracle_lbr.json), fed to the
// MPC with the oracle's state and references, warm-started along the run as in the controller:
// per-joint objective (simulated from the returned inputs, not from the solver's condensing)
// within 1e-6 relative of the exact optimum, and the first input within 1e-4 rad/s^2.
// H is positive definite (lambda_min = 2R = 4e-3), so every QP has a unique minimiser; the
// first input is compared at every step (none is exempt). Each solve stays within the iteration
// caps and carries a certificate of the stated suboptimality that bounds its distance to the
// oracle. The oracle's QP has no terminal braking rows (firmware/mpc/README.md): where its optimum
// ends the horizon in a state that cannot brake in time, the firmware's QP is a different (smaller)
// one; those steps are compared with the independent dense solver on the QP with the braking
// rows instead, and must be few.
#include <gtest/gtest.h>

#include <cmath>

#include "firmware/mpc/tracking_mpc.hpp"
#include "tests/mpc/dense_qp_reference.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"
#include "tests/mpc/oracle_joint_limits.hpp"

namespace needle::mpc::test {
namespace {

// The oracle's objectives reach 1e-50 near rest; below this absolute level (the oracle's own
// primal tolerance is 1e-10 rad, i.e. ~1e-14 in V there) a relative test is meaningless.
constexpr double kObjectiveFloor = 1e-12;

// Optimum of joint j's QP with the braking rows (no softening: the oracle's states admit it).
double braking_optimum(const OracleData& data, const OracleStep& st, int j) {
  const JointLimits limits = oracle_joint_limits(data, j);
  const HorizonPoints q_ref = st.xr.col(j), qd_ref = st.xr.col(kJoints + j);
  const HorizonInputs u_ref = st.ur.col(j);
  const DenseQpSolution exact = solve_dense_qp(
      build_dense_qp(TrackingWeights{}, st.x(j), st.x(kJoints + j), q_ref, qd_ref, u_ref, limits));
  EXPECT_TRUE(exact.solved);
  return exact.objective;
}

TEST(MpcOracleSteps, ObjectiveAndFirstInputMatchExactSolver) {
  const OracleData& data = oracle();
  ASSERT_EQ(data.scenarios.size(), 3u);
  for (const OracleScenario& sc : data.scenarios) {
    TrackingMpc mpc;
    double worst_rel = 0.0, worst_du = 0.0;
    int worst_iterations = 0, converged = 0, worst_outer = 0, braking_steps = 0;
    double worst_bound = 0.0;
    for (const OracleStep& st : sc.steps) {
      const MpcStep out = mpc.step(st.x, st.xr, st.ur);
      EXPECT_NE(out.status, SolveStatus::kInvalidInput) << sc.name << " k=" << st.k;
      converged += out.status == SolveStatus::kConverged;
      for (int j = 0; j < kJoints; ++j) {
        const JointSolution& sol = mpc.last_solution(j);
        const double v = simulated_objective(st.x(j), st.x(kJoints + j), st.xr.col(j),
                                             st.xr.col(kJoints + j), st.ur.col(j), sol.inputs);
        double v_star = st.objective(j);
        if (std::fabs(v - v_star) > 1e-6 * std::fabs(v_star) + kObjectiveFloor) {
          // The braking rows cut the oracle's optimum off: its QP is a relaxation of ours.
          const double v_braking = braking_optimum(data, st, j);
          EXPECT_GE(v_braking, v_star * (1.0 - 1e-9)) << sc.name << " k=" << st.k << " joint " << j;
          v_star = v_braking;
          ++braking_steps;
        }
        EXPECT_LE(std::fabs(v - v_star), 1e-6 * std::fabs(v_star) + kObjectiveFloor)
            << sc.name << " k=" << st.k << " joint " << j;
        EXPECT_NEAR(out.input(j), st.u0(j), 1e-4) << sc.name << " k=" << st.k << " joint " << j;
        EXPECT_LE(sol.inputs.cwiseAbs().maxCoeff(), data.qdd_max(j) * (1 + 1e-15));
        if (std::fabs(v - v_star) > kObjectiveFloor)
          worst_rel = std::fmax(worst_rel, std::fabs(v - v_star) / std::fabs(v_star));
        worst_du = std::fmax(worst_du, std::fabs(out.input(j) - st.u0(j)));
        worst_iterations = std::max(worst_iterations, sol.newton_iterations);
        EXPECT_LE(sol.newton_iterations, generated::kMaxNewtonIterations);
        EXPECT_LE(sol.outer_iterations, generated::kMaxOuterIterations);
        worst_outer = std::max(worst_outer, sol.outer_iterations);
        // The run-time certificate: it proves the stated suboptimality, and it really bounds the
        // distance to the exact optimum, up to the oracle's own KKT accuracy (its meta block:
        // primal violation <= 6.7e-10 times our multipliers, complementarity <= 1.3e-6, rounding).
        EXPECT_LE(sol.suboptimality_bound,
                  generated::kCertifiedRelativeSuboptimality * std::fabs(v) +
                      generated::kCertifiedAbsoluteSuboptimality)
            << sc.name << " k=" << st.k << " joint " << j;
        EXPECT_LE(v - v_star, sol.suboptimality_bound + 1e-9 * sol.multipliers.lpNorm<1>() + 2e-6 +
                                  1e-12 * std::fabs(v_star) + kObjectiveFloor)
            << sc.name << " k=" << st.k << " joint " << j;
        worst_bound =
            std::fmax(worst_bound, sol.suboptimality_bound /
                                       (generated::kCertifiedRelativeSuboptimality * std::fabs(v) +
                                        generated::kCertifiedAbsoluteSuboptimality));
      }
    }
    RecordProperty(sc.name + "_worst_rel_objective", std::to_string(worst_rel));
    std::printf(
        "%s: %zu steps x 7 joints, worst rel objective %.3e, worst |du0| %.3e rad/s^2, "
        "worst Newton iterations %d (cap %d), worst outer %d (cap %d), worst certified bound %.2e "
        "of its tolerance, %d steps with status converged, %d joint solves where the braking rows "
        "cut "
        "the oracle's optimum off\n",
        sc.name.c_str(), sc.steps.size(), worst_rel, worst_du, worst_iterations,
        generated::kMaxNewtonIterations, worst_outer, generated::kMaxOuterIterations, worst_bound,
        converged, braking_steps);
    EXPECT_LE(braking_steps, static_cast<int>(sc.steps.size()) / 20)
        << sc.name;  // few: the oracle's loops stay admissible
  }
}

}  // namespace
}  // namespace needle::mpc::test
