// Closed loop: the MPC drives the double-integrator plant (the oracle's plant, no mismatch) over
// the oracle's 400 steps with references from the scenario formulas; the closed-loop cost must be
// within 0.1 % of the exact solver's J_cl, and the plant must stay inside the position and
// velocity limits (<= 1e-9) - in the near-limit scenario it sits on the 120 deg bound.
#include <gtest/gtest.h>

#include <cmath>

#include "firmware/mpc/tracking_mpc.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"
#include "tests/support/alloc_counter.hpp"

namespace needle::mpc::test {
namespace {

constexpr double kTs = kSamplePeriod_s;

struct ClosedLoop {
  double cost = 0.0, position_violation = 0.0, velocity_violation = 0.0, input_violation = 0.0;
  int worst_iterations = 0;
  bool all_converged = true;
};

ClosedLoop run(const OracleScenario& sc, const OracleData& data) {
  ClosedLoop r;
  TrackingMpc mpc;
  JointState x = sc.x0;
  ReferenceStates xr;
  ReferenceInputs ur;
  for (int k = 0; k <= 400; ++k) {
    for (int j = 0; j < kJoints; ++j) {
      r.position_violation = std::fmax(r.position_violation, std::fabs(x(j)) - data.q_max(j));
      r.velocity_violation =
          std::fmax(r.velocity_violation, std::fabs(x(kJoints + j)) - data.qd_max(j));
    }
    if (k == 400) break;
    scenario_reference(sc.name, sc.x0, k, xr, ur);
    const MpcStep out = mpc.step(x, xr, ur);
    r.all_converged = r.all_converged && out.status == SolveStatus::kConverged;
    r.worst_iterations = std::max(r.worst_iterations, out.max_newton_iterations);
    for (const JointReport& jr : out.joints) {
      // Within the a-priori caps, and every step carries a certificate of the stated suboptimality.
      EXPECT_LE(jr.newton_iterations, generated::kMaxNewtonIterations) << sc.name << " k=" << k;
      EXPECT_LE(jr.outer_iterations, generated::kMaxOuterIterations) << sc.name << " k=" << k;
      EXPECT_LE(jr.suboptimality_bound,
                generated::kCertifiedRelativeSuboptimality * std::fabs(jr.objective) +
                    generated::kCertifiedAbsoluteSuboptimality)
          << sc.name << " k=" << k;
    }
    for (int j = 0; j < kJoints; ++j) {
      const double eq = x(j) - xr(0, j), eqd = x(kJoints + j) - xr(0, kJoints + j),
                   eu = out.input(j) - ur(0, j);
      r.cost += 1e6 * eq * eq + 2e-3 * eqd * eqd + 2e-3 * eu * eu;
      r.input_violation = std::fmax(r.input_violation, std::fabs(out.input(j)) - data.qdd_max(j));
      x(j) += kTs * x(kJoints + j) + 0.5 * kTs * kTs * out.input(j);
      x(kJoints + j) += kTs * out.input(j);
    }
  }
  return r;
}

TEST(MpcClosedLoop, ReferencesFromFormulasMatchOracleSteps) {
  // Guards the test's own reference generator against the oracle's stored references.
  const OracleData& data = oracle();
  for (const OracleScenario& sc : data.scenarios) {
    ReferenceStates xr;
    ReferenceInputs ur;
    for (const OracleStep& st : sc.steps) {
      scenario_reference(sc.name, sc.x0, st.k, xr, ur);
      ASSERT_LE((xr - st.xr).cwiseAbs().maxCoeff(), 1e-12) << sc.name << " k=" << st.k;
      ASSERT_LE((ur - st.ur).cwiseAbs().maxCoeff(), 1e-12) << sc.name << " k=" << st.k;
    }
  }
}

TEST(MpcClosedLoop, CostWithinTenthOfAPercentAndLimitsHeld) {
  const OracleData& data = oracle();
  for (const OracleScenario& sc : data.scenarios) {
    const ClosedLoop r = run(sc, data);
    const double rel = (r.cost - sc.closed_loop_cost) / sc.closed_loop_cost;
    std::printf(
        "%s: J_cl %.10g vs exact %.10g (rel %+.3e), violation q %.2e qd %.2e u %.2e, worst "
        "Newton iterations %d\n",
        sc.name.c_str(), r.cost, sc.closed_loop_cost, rel, std::fmax(0.0, r.position_violation),
        std::fmax(0.0, r.velocity_violation), std::fmax(0.0, r.input_violation),
        r.worst_iterations);
    EXPECT_LE(std::fabs(rel), 1e-3) << sc.name;
    EXPECT_LE(r.position_violation, 1e-9) << sc.name;
    EXPECT_LE(r.velocity_violation, 1e-9) << sc.name;
    EXPECT_LE(r.input_violation, 1e-12) << sc.name;
  }
}

// Every step of every scenario must converge: in the near-limit approach the exact active-set
// solve meets nearly dependent position rows and degenerate vertices (firmware/mpc/README.md).
TEST(MpcClosedLoop, EveryStepReportsConverged) {
  const OracleData& data = oracle();
  for (const OracleScenario& sc : data.scenarios)
    EXPECT_TRUE(run(sc, data).all_converged) << sc.name;
}

TEST(MpcClosedLoop, NoHeapAllocationInTheControlStep) {
  const OracleData& data = oracle();
  const OracleScenario& sc = data.scenarios[2];  // near-limit: the Newton and polish paths run
  TrackingMpc mpc;
  int steps = 0;
  needle::test::AllocationGuard guard;
  for (const OracleStep& st : sc.steps) {
    const MpcStep out = mpc.step(st.x, st.xr, st.ur);
    steps += out.status != SolveStatus::kInvalidInput;
  }
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_EQ(steps, static_cast<int>(sc.steps.size()));
}

TEST(MpcInputs, InvalidDataIsRejectedAndWarmStartKept) {
  const OracleStep& st = oracle().scenarios[0].steps[0];
  TrackingMpc mpc;
  const MpcStep good = mpc.step(st.x, st.xr, st.ur);
  ASSERT_EQ(good.status, SolveStatus::kConverged);
  JointState bad_x = st.x;
  bad_x(3) = std::nan("");
  MpcStep out = mpc.step(bad_x, st.xr, st.ur);
  EXPECT_EQ(out.status, SolveStatus::kInvalidInput);
  EXPECT_EQ(out.input, JointInput::Zero());
  ReferenceStates bad_xr = st.xr;
  bad_xr(5, 9) = 1e9;
  out = mpc.step(st.x, bad_xr, st.ur);
  EXPECT_EQ(out.status, SolveStatus::kInvalidInput);
  ReferenceInputs bad_ur = st.ur;
  bad_ur(2, 1) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(mpc.step(st.x, st.xr, bad_ur).status, SolveStatus::kInvalidInput);
}

}  // namespace
}  // namespace needle::mpc::test
