// Randomised agreement with an independent exact solver: thousands of random joint states inside
// the limits (including states from which the limits cannot be met and the documented softening
// applies) and random previewed references, each solved cold and then warm-started one control
// step later as in the controller. The reference (tests/mpc/dense_qp_reference.hpp) builds the QP
// from the state-space model and solves it with a dual active-set method; limits come from the
// oracle file, not from the generated header. Every solve must converge within the caps, and its
// run-time certificate (qp_certificate.hpp) must bound its true distance to the exact optimum.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "firmware/mpc/joint_qp.hpp"
#include "tests/mpc/dense_qp_reference.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"
#include "tests/mpc/oracle_joint_limits.hpp"

namespace needle::mpc::test {
namespace {

#if defined(NEEDLE_MPC_RANDOM_CASES)
constexpr int kCases = NEEDLE_MPC_RANDOM_CASES;  // cross builds under qemu (CMake)
#elif defined(NDEBUG)
constexpr int kCases = 2000;  // x 2 solves (cold, then warm one step later)
#else
constexpr int kCases = 300;  // unoptimised Eigen in the reference solver is ~50x slower
#endif
constexpr double kTs = kSamplePeriod_s;
constexpr double kObjectiveFloor = 1e-12;  // absolute floor of the relative objective test

struct Reference {
  HorizonPoints q, qd;
  HorizonInputs u;
};

// A random reference of one of four shapes, sampled at t = (step + i) Ts; targets up to 15 %
// beyond the position limit so that the position rows become active.
class ReferenceShape {
 public:
  ReferenceShape(std::mt19937_64& rng, double q_max, double qd_max) {
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    kind_ = static_cast<int>(rng() % 4);
    offset_ = 1.15 * q_max * unit(rng);
    amplitude_ = 0.3 * q_max * unit(rng);
    omega_ = 2.0 * 3.14159265358979 * (0.1 + 2.0 * std::fabs(unit(rng)));
    slope_ = qd_max * unit(rng);
  }
  Reference at(int step) const {
    Reference r;
    for (int i = 0; i <= kHorizon; ++i) {
      const double t = (step + i) * kTs;
      double q = offset_, qd = 0.0, qdd = 0.0;
      if (kind_ == 1) {
        q += amplitude_ * std::sin(omega_ * t);
        qd = amplitude_ * omega_ * std::cos(omega_ * t);
        qdd = -amplitude_ * omega_ * omega_ * std::sin(omega_ * t);
      } else if (kind_ == 2) {
        q += slope_ * t;
        qd = slope_;
      } else if (kind_ == 3) {
        q = (step + i < 15) ? offset_ : -offset_;  // a step inside the horizon
      }
      r.q(i) = q;
      r.qd(i) = qd;
      if (i < kHorizon) r.u(i) = qdd;
    }
    return r;
  }

 private:
  int kind_ = 0;
  double offset_ = 0.0, amplitude_ = 0.0, omega_ = 0.0, slope_ = 0.0;
};

struct Agreement {
  double worst_rel_objective = 0.0, worst_du0 = 0.0, worst_violation = 0.0,
         worst_certificate_rel = 0.0;
  int worst_outer = 0;
  int worst_iterations = 0, softened = 0, checked = 0, capped = 0;
};

void compare(int joint, double q0, double qd0, const Reference& r, const JointWarmStart& warm,
             JointSolution& sol, Agreement& agg, const char* what) {
  const OracleData& data = oracle();
  const TrackingWeights weights;
  const JointLimits limits = oracle_joint_limits(data, joint);
  bool softened = false;
  const JointLimits soft = soften_for_braking(weights, q0, qd0, limits, softened);
  const DenseQp qp = build_dense_qp(weights, q0, qd0, r.q, r.qd, r.u, soft);
  const DenseQpSolution exact = solve_dense_qp(qp);
  ASSERT_TRUE(exact.solved) << what << " joint " << joint << " q0 " << q0 << " qd0 " << qd0;

  const JointProblem problem = build_joint_problem(joint, q0, qd0, r.q, r.qd, r.u);
  solve_joint(problem, warm, sol);
  EXPECT_LE(exact.max_violation, 1e-8)
      << what << " joint " << joint << " q0 " << q0 << " qd0 " << qd0;

  EXPECT_LE(sol.newton_iterations, generated::kMaxNewtonIterations);
  EXPECT_LE(sol.outer_iterations, generated::kMaxOuterIterations);
  EXPECT_LE(sol.inputs.cwiseAbs().maxCoeff(),
            limits.input_limit * (1 + 1e-15));  // also when capped
  agg.worst_iterations = std::max(agg.worst_iterations, sol.newton_iterations);
  agg.worst_outer = std::max(agg.worst_outer, sol.outer_iterations);
  agg.softened += softened;
  ++agg.checked;
  if (sol.status == SolveStatus::kIterationCap) {
    ++agg.capped;
    std::printf(
        "capped: %s joint %d q0 %.17g qd0 %.17g newton %d outer %d primal %.3e stat %.3e bound "
        "%.3e V %.6e "
        "max|y| %.3e\n",
        what, joint, q0, qd0, sol.newton_iterations, sol.outer_iterations, sol.primal_residual,
        sol.stationarity_residual, sol.suboptimality_bound, sol.objective,
        sol.multipliers.cwiseAbs().maxCoeff());
    return;
  }
  // A solve that reports convergence must be exact: this is what the supervisor relies on.
  const SolveStatus expected =
      softened ? SolveStatus::kStateConstraintsSoftened : SolveStatus::kConverged;
  EXPECT_EQ(sol.status, expected) << what << " joint " << joint << " q0 " << q0 << " qd0 " << qd0;
  const Eigen::VectorXd u = sol.inputs;
  const double v = 0.5 * u.dot(qp.hessian * u) + qp.linear.dot(u) + qp.constant;
  const double rel = std::fabs(v - exact.objective) / std::fabs(exact.objective);
  EXPECT_LE(std::fabs(v - exact.objective), 1e-6 * std::fabs(exact.objective) + kObjectiveFloor)
      << what << " joint " << joint << " q0 " << q0 << " qd0 " << qd0;
  EXPECT_NEAR(u(0), exact.inputs(0), 1e-4)
      << what << " joint " << joint << " q0 " << q0 << " qd0 " << qd0;
  // Constraint rows of G are in rad/s^2 (inputs), rad and rad/s (states).
  const double violation =
      std::fmax(0.0, (qp.constraint_matrix * u - qp.constraint_bound).maxCoeff());
  EXPECT_LE(violation, 1e-9) << what << " joint " << joint << " q0 " << q0 << " qd0 " << qd0;
  // The run-time certificate must bound the true suboptimality. The reference's objective is exact
  // only up to its own infeasibility times the multipliers (first order; they reach 2e8 on the
  // softened slivers) and the rounding of the two objective evaluations (~1e-13 relative).
  const double reference_error =
      sol.multipliers.lpNorm<1>() * exact.max_violation + 1e-13 * std::fabs(exact.objective);
  EXPECT_LE(v - exact.objective, sol.suboptimality_bound + reference_error + kObjectiveFloor)
      << what << " joint " << joint << " q0 " << q0 << " qd0 " << qd0 << " V* " << exact.objective
      << " ref violation " << exact.max_violation << " our violation " << sol.primal_residual
      << " max|y| " << sol.multipliers.cwiseAbs().maxCoeff();
  EXPECT_LE(sol.suboptimality_bound,
            generated::kCertifiedRelativeSuboptimality * std::fabs(exact.objective) +
                generated::kCertifiedAbsoluteSuboptimality + reference_error);
  agg.worst_certificate_rel = std::fmax(agg.worst_certificate_rel,
                                        sol.suboptimality_bound / std::fmax(std::fabs(v), 1e-300));
  if (std::fabs(v - exact.objective) > kObjectiveFloor)
    agg.worst_rel_objective = std::fmax(agg.worst_rel_objective, rel);
  agg.worst_du0 = std::fmax(agg.worst_du0, std::fabs(u(0) - exact.inputs(0)));
  agg.worst_violation = std::fmax(agg.worst_violation, violation);
}

Agreement run_random_cases() {
  const OracleData& data = oracle();
  std::mt19937_64 rng(20240611);  // fixed seed: reproducible cases
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Agreement agg;
  for (int c = 0; c < kCases && !::testing::Test::HasFatalFailure(); ++c) {
    const int joint = static_cast<int>(rng() % kJoints);
    const double q_max = data.q_max(joint), qd_max = data.qd_max(joint);
    // Half the states anywhere inside the limits, half within 5 % of a position limit.
    const double q0 = (c % 2 == 0)
                          ? q_max * unit(rng)
                          : std::copysign(q_max * (0.95 + 0.05 * std::fabs(unit(rng))), unit(rng));
    const double qd0 = qd_max * unit(rng);
    const ReferenceShape shape(rng, q_max, qd_max);
    const Reference r0 = shape.at(0);
    JointSolution cold;
    compare(joint, q0, qd0, r0, JointWarmStart{}, cold, agg, "cold");
    // One control step later, warm-started from the shifted solution.
    JointWarmStart warm;
    shift_into_warm_start(cold, warm);
    const double u0 = cold.inputs(0);
    JointSolution next;
    compare(joint, q0 + kTs * qd0 + 0.5 * kTs * kTs * u0, qd0 + kTs * u0, shape.at(1), warm, next,
            agg, "warm");
  }
  std::printf(
      "%d solves (%d softened, %d at the iteration cap): converged ones: worst rel objective %.3e, "
      "worst |du0| %.3e rad/s^2, worst violation %.3e, worst certified bound %.3e relative; worst "
      "Newton "
      "iterations %d (cap %d), worst outer %d (cap %d)\n",
      agg.checked, agg.softened, agg.capped, agg.worst_rel_objective, agg.worst_du0,
      agg.worst_violation, agg.worst_certificate_rel, agg.worst_iterations,
      generated::kMaxNewtonIterations, agg.worst_outer, generated::kMaxOuterIterations);
  return agg;
}

// The cases run once per process (the per-solve checks report in the first test that asks).
const Agreement& random_cases() {
  static const Agreement agg = run_random_cases();
  return agg;
}

TEST(MpcRandomised, ConvergedSolvesAgreeWithIndependentExactSolver) {
  const Agreement& agg = random_cases();
  EXPECT_GT(agg.softened, kCases / 20);  // the softened path is exercised
  EXPECT_EQ(agg.checked, 2 * kCases);
}

// Formerly a known defect (8 of 4000 cold starts near a position limit ended at the cap): the
// exact polish now adds the input bound the stalled iterate missed (primal active-set step), and
// Newton steps without strict decrease hand over to the outer loop. Every solve must converge.
TEST(MpcRandomised, EveryRandomSolveConverges) {
  EXPECT_EQ(random_cases().capped, 0);
  EXPECT_EQ(random_cases().checked, 2 * kCases);
}

}  // namespace
}  // namespace needle::mpc::test
