// The active-set method on the input box's faces (firmware/mpc/box_face_solve.hpp) against the
// independent exact solver (tests/mpc/dense_qp_reference.hpp: the QP built from the state-space
// model, solved by a dual active-set method; limits from the oracle file). Random joint states and
// references that drive the inputs onto their bounds, each started from the exact optimum's face,
// from a face one bound short or one too many (a primal and a dual step), and one control step
// later from the shifted optimum (the controller's warm start).
// A returned point must be the exact optimum; a problem whose optimum holds a state row on its
// limit must be refused.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "firmware/mpc/box_face_solve.hpp"
#include "firmware/mpc/horizon_model.hpp"
#include "tests/mpc/dense_qp_reference.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"
#include "tests/mpc/oracle_joint_limits.hpp"

namespace needle::mpc::test {
namespace {

constexpr int kN = kHorizon;
constexpr int kCases = 1500;

struct Case {
  int joint = 0;
  double q0 = 0.0, qd0 = 0.0;
  HorizonPoints q_ref, qd_ref;
  HorizonInputs u_ref;
};

// A state at rest or moving anywhere inside 80 % of the limits, and a constant target up to the
// whole range away: the first inputs saturate, and for far targets the velocity rows engage.
Case random_case(std::mt19937_64& rng, const OracleData& data) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Case c;
  c.joint = static_cast<int>(rng() % kJoints);
  const double q_max = data.q_max(c.joint), qd_max = data.qd_max(c.joint);
  c.q0 = 0.8 * q_max * unit(rng);
  c.qd0 = 0.5 * qd_max * unit(rng);
  const double target = 0.8 * q_max * unit(rng);
  c.q_ref.setConstant(target);
  c.qd_ref.setZero();
  c.u_ref.setZero();
  return c;
}

struct Exact {
  DenseQp qp;
  DenseQpSolution solution;
  bool row_active = false;  // a state row of the optimum on its limit (multiplier > 0)
};

Exact exact_solution(const Case& c) {
  const JointLimits limits = oracle_joint_limits(oracle(), c.joint);
  Exact e;
  e.qp = build_dense_qp(TrackingWeights{}, c.q0, c.qd0, c.q_ref, c.qd_ref, c.u_ref, limits);
  e.solution = solve_dense_qp(e.qp);
  for (Eigen::Index i = 2 * kN; i < e.solution.multipliers.size(); ++i)
    e.row_active = e.row_active || e.solution.multipliers(i) > 0.0;
  return e;
}

double dense_objective(const DenseQp& qp, const HorizonInputs& u) {
  const Eigen::VectorXd v = u;
  return 0.5 * v.dot(qp.hessian * v) + qp.linear.dot(v) + qp.constant;
}

// The rounding of dense_objective: its terms can be far larger than their sum.
double objective_rounding(const DenseQp& qp, const HorizonInputs& u) {
  const Eigen::VectorXd v = u;
  return 1e-13 * (0.5 * std::fabs(v.dot(qp.hessian * v)) + std::fabs(qp.linear.dot(v)) +
                  std::fabs(qp.constant));
}

// The solver's tolerance for this problem, as solve_joint computes it.
double stationarity_tolerance(const JointProblem& p) {
  HorizonInputs f;
  detail::linear_term(p, f);
  return generated::kStationarityTolerance * std::fmax(1.0, f.cwiseAbs().maxCoeff());
}

struct Tally {
  int offered = 0, accepted = 0, refused_with_active_row = 0, accepted_with_active_row = 0;
  double worst_rel_objective = 0.0, worst_du0 = 0.0;
};

// Runs the method from `start`; an accepted point must match the exact optimum.
void check_from(const Case& c, const Exact& e, const HorizonInputs& start, Tally& t,
                const char* what) {
  const JointProblem p = build_joint_problem(c.joint, c.q0, c.qd0, c.q_ref, c.qd_ref, c.u_ref);
  ASSERT_FALSE(p.softened);
  JointSolution out;
  ++t.offered;
  const bool accepted = detail::solve_on_box_faces(p, start, stationarity_tolerance(p), out);
  if (!accepted) {
    t.refused_with_active_row += e.row_active;
    return;
  }
  ++t.accepted;
  t.accepted_with_active_row += e.row_active;
  EXPECT_EQ(out.status, SolveStatus::kConverged) << what;
  EXPECT_EQ(out.multipliers.cwiseAbs().maxCoeff(), 0.0) << what;
  const double v = dense_objective(e.qp, out.inputs), v_star = e.solution.objective;
  const double rel = std::fabs(v - v_star) / std::fmax(std::fabs(v_star), 1e-300);
  const double rounding =
      objective_rounding(e.qp, out.inputs) + objective_rounding(e.qp, e.solution.inputs);
  EXPECT_LE(std::fabs(v - v_star), 1e-9 * std::fabs(v_star) + rounding)
      << what << " joint " << c.joint << " q0 " << c.q0 << " qd0 " << c.qd0;
  EXPECT_LE(v - v_star, out.suboptimality_bound + rounding) << what;
  const Eigen::VectorXd u = out.inputs;
  EXPECT_LE((e.qp.constraint_matrix * u - e.qp.constraint_bound).maxCoeff(), 1e-9) << what;
  t.worst_rel_objective = std::fmax(t.worst_rel_objective, rel);
  t.worst_du0 = std::fmax(t.worst_du0, std::fabs(out.inputs(0) - e.solution.inputs(0)));
}

// The exact optimum with its bound set changed: `extra` more inputs moved onto a bound (taken
// from the free ones nearest to theirs), or `fewer` bound ones moved just inside.
HorizonInputs perturbed_face(const Exact& e, double a, int extra, int fewer) {
  HorizonInputs u = e.solution.inputs;
  for (int k = 0; k < kN && (extra > 0 || fewer > 0); ++k) {
    const bool at_bound = std::fabs(u(k)) >= a * (1.0 - 1e-12);
    if (!at_bound && extra > 0) {
      u(k) = u(k) >= 0.0 ? a : -a;
      --extra;
    } else if (at_bound && fewer > 0) {
      u(k) *= 0.5;
      --fewer;
    }
  }
  return u;
}

TEST(MpcBoxFaceSolve, AcceptedPointsAreTheExactOptimumAndActiveRowsAreRefused) {
  const OracleData& data = oracle();
  std::mt19937_64 rng(20261225);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Tally exact_face, primal, dual, shifted_start;
  int box_only = 0, saturated = 0, shifted_box_only = 0;
  for (int n = 0; n < kCases && !::testing::Test::HasFailure(); ++n) {
    const Case c = random_case(rng, data);
    const Exact e = exact_solution(c);
    ASSERT_TRUE(e.solution.solved);
    const double a = data.qdd_max(c.joint);
    int at_bound = 0;
    for (int k = 0; k < kN; ++k) at_bound += std::fabs(e.solution.inputs(k)) >= a * (1 - 1e-12);
    box_only += !e.row_active;
    saturated += at_bound > 0;
    check_from(c, e, e.solution.inputs, exact_face, "exact face");
    check_from(c, e, perturbed_face(e, a, 0, 1), primal, "one bound short");
    check_from(c, e, perturbed_face(e, a, 1, 0), dual, "one bound too many");
    // One control step later (u_0 applied, the same target), from the shifted optimum.
    const double u0 = e.solution.inputs(0), ts = kSamplePeriod_s;
    Case next = c;
    next.q0 = c.q0 + ts * c.qd0 + 0.5 * ts * ts * u0;
    next.qd0 = c.qd0 + ts * u0;
    const Exact e_next = exact_solution(next);
    ASSERT_TRUE(e_next.solution.solved);
    HorizonInputs shifted;
    shifted.head(kN - 1) = e.solution.inputs.tail(kN - 1);
    shifted(kN - 1) = e.solution.inputs(kN - 1);
    shifted_box_only += !e_next.row_active;
    check_from(next, e_next, shifted, shifted_start, "shifted optimum");
  }
  std::printf(
      "%d cases (%d with no state row active, %d with a saturated input); accepted / offered: "
      "exact face %d / %d, one short %d / %d, one too many %d / %d, shifted %d / %d (%d box-only); "
      "worst rel "
      "objective %.2e, worst |du0| %.2e rad/s^2\n",
      kCases, box_only, saturated, exact_face.accepted, exact_face.offered, primal.accepted,
      primal.offered, dual.accepted, dual.offered, shifted_start.accepted, shifted_start.offered,
      shifted_box_only,
      std::fmax(std::fmax(exact_face.worst_rel_objective, primal.worst_rel_objective),
                std::fmax(dual.worst_rel_objective, shifted_start.worst_rel_objective)),
      std::fmax(std::fmax(exact_face.worst_du0, primal.worst_du0),
                std::fmax(dual.worst_du0, shifted_start.worst_du0)));
  // The cases exercise both kinds (saturated inputs with and without an active row).
  EXPECT_GT(saturated, kCases / 2);
  EXPECT_GT(box_only, kCases / 4);
  EXPECT_GT(kCases - box_only, kCases / 10);
  // Never accepted where the optimum needs a state row; from the optimum's own face every box-only
  // problem is solved, and nearly all one change away or from the shifted optimum (the method
  // gives up after kMaxBoxFaceChanges changes of the face, which a few of them need).
  for (const Tally* t : {&exact_face, &primal, &dual, &shifted_start})
    EXPECT_EQ(t->accepted_with_active_row, 0);
  EXPECT_EQ(exact_face.accepted, box_only);
  EXPECT_GE(primal.accepted, 0.99 * box_only);
  EXPECT_GE(dual.accepted, 0.99 * box_only);
  EXPECT_GE(shifted_start.accepted, 0.95 * shifted_box_only);
}

}  // namespace
}  // namespace needle::mpc::test
