// The face method from the warm start (firmware/mpc/box_face_solve.hpp: inputs on bounds, a held
// prefix of position rows or a run of velocity rows) against the independent exact solver
// (tests/mpc/dense_qp_reference.hpp: the QP built from the state-space model, solved by a dual
// active-set method; limits from the oracle file).
// 1. Random joint states and references that drive the inputs onto their bounds (and for far
//    targets into the velocity limits), each started from the exact optimum's face, from a face
//    one bound short or one too many (a primal and a dual step), and one control step later from
//    the shifted optimum (the controller's warm start, shift_into_warm_start's multipliers).
// 2. Joints at or just inside a position limit, moving slowly, with a reference beyond it: the
//    optimum holds q_1..q_K on the limit. Started from the optimum's face (its multipliers) and
//    one step later from the shifted optimum.
// A returned point must be the exact optimum with the reference's multipliers; an optimum holding
// any other rows must be refused.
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
#if defined(NEEDLE_MPC_FACE_CASES)
// Cross builds under qemu and sanitizer builds (CMake): the dense reference dominates the time.
constexpr int kCases = NEEDLE_MPC_FACE_CASES;
constexpr int kHeldCases = NEEDLE_MPC_FACE_CASES / 2;
#else
constexpr int kCases = 1500;
constexpr int kHeldCases = 600;
#endif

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
  HorizonRows y = HorizonRows::Zero();  // the state rows' multipliers, + on upper limits
  bool row_active = false;              // a state row of the optimum on its limit
  bool prefix_only = false;             // ... and those rows are q_1..q_K on one limit
  bool run_only = false;                // ... or consecutive velocity rows on one limit
};

Exact exact_solution(const Case& c) {
  const JointLimits limits = oracle_joint_limits(oracle(), c.joint);
  Exact e;
  e.qp = build_dense_qp(TrackingWeights{}, c.q0, c.qd0, c.q_ref, c.qd_ref, c.u_ref, limits);
  e.solution = solve_dense_qp(e.qp);
  // G's rows: u upper, u lower, then per stage q upper, q lower, qd upper, qd lower, then each
  // braking row upper, lower.
  const Eigen::VectorXd& m = e.solution.multipliers;
  for (int k = 0; k < kN; ++k) {
    e.y(2 * k) = m(2 * kN + 4 * k) - m(2 * kN + 4 * k + 1);
    e.y(2 * k + 1) = m(2 * kN + 4 * k + 2) - m(2 * kN + 4 * k + 3);
  }
  for (int b = 0; b < kBrakingRows; ++b)
    e.y(kStageRows + b) = m(6 * kN + 2 * b) - m(6 * kN + 2 * b + 1);
  // The active rows' pattern: a prefix q_1..q_K, a run qd_{s+1}..qd_{e+1}, or other.
  int first = -1, last = -1, kind = -1;  // kind: 0 position, 1 velocity
  bool other = false;
  for (int i = 0; i < kStateRows; ++i) {
    if (e.y(i) == 0.0) continue;
    e.row_active = true;
    const int stage = i / 2, row_kind = i >= kStageRows ? 2 : i % 2;
    if (first < 0) {
      first = last = stage;
      kind = row_kind;
      other = kind == 2 || (kind == 0 && stage != 0);
    } else if (row_kind == kind && stage == last + 1 && e.y(i) * e.y(2 * first + kind) > 0.0) {
      last = stage;
    } else {
      other = true;
    }
  }
  e.prefix_only = e.row_active && !other && kind == 0;
  e.run_only = e.row_active && !other && kind == 1;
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
  int offered = 0, accepted = 0, accepted_box_only = 0, accepted_prefix = 0, accepted_run = 0,
      accepted_other = 0;
  double worst_rel_objective = 0.0, worst_du0 = 0.0, worst_multiplier = 0.0;
};

// Runs the method from `warm`; an accepted point must match the exact optimum.
void check_from(const Case& c, const Exact& e, const JointWarmStart& warm, Tally& t,
                const char* what) {
  const JointProblem p = build_joint_problem(c.joint, c.q0, c.qd0, c.q_ref, c.qd_ref, c.u_ref);
  ASSERT_FALSE(p.softened);
  JointSolution out;
  ++t.offered;
  if (!detail::solve_on_box_faces(p, warm, stationarity_tolerance(p), out)) return;
  ++t.accepted;
  t.accepted_box_only += !e.row_active;
  t.accepted_prefix += e.prefix_only;
  t.accepted_run += e.run_only;
  t.accepted_other += e.row_active && !e.prefix_only && !e.run_only;
  EXPECT_EQ(out.status, SolveStatus::kConverged) << what;
  // The multipliers are unique here (the held rows fix their inputs one by one).
  const double y_scale = std::fmax(1.0, e.y.cwiseAbs().maxCoeff());
  EXPECT_LE((out.multipliers - e.y).cwiseAbs().maxCoeff(), 1e-6 * y_scale) << what;
  t.worst_multiplier =
      std::fmax(t.worst_multiplier, (out.multipliers - e.y).cwiseAbs().maxCoeff() / y_scale);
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

JointWarmStart warm_from(const HorizonInputs& inputs, const HorizonRows& multipliers) {
  JointWarmStart warm;
  warm.inputs = inputs;
  warm.multipliers = multipliers;
  warm.valid = true;
  return warm;
}

// The controller's warm start one control step later: the exact solution shifted as
// shift_into_warm_start does, and the state after u_0 (the same target).
void next_step(const Case& c, const Exact& e, Case& next, JointWarmStart& warm) {
  JointSolution solution;
  solution.inputs = e.solution.inputs;
  solution.multipliers = e.y;
  solution.status = SolveStatus::kConverged;
  shift_into_warm_start(solution, warm);
  const double u0 = e.solution.inputs(0), ts = kSamplePeriod_s;
  next = c;
  next.q0 = c.q0 + ts * c.qd0 + 0.5 * ts * ts * u0;
  next.qd0 = c.qd0 + ts * u0;
}

// The next step's problem solved from the controller's warm start; its exact solution returned.
Exact check_one_step_later(const Case& c, const Exact& e, Tally& t, const char* what) {
  Case next;
  JointWarmStart warm;
  next_step(c, e, next, warm);
  const Exact e_next = exact_solution(next);
  EXPECT_TRUE(e_next.solution.solved) << what;
  if (e_next.solution.solved) check_from(next, e_next, warm, t, what);
  return e_next;
}

void print_tally(const char* what, const Tally& t) {
  std::printf(
      "  %-22s accepted %4d / %4d (box-only %d, held prefix %d, velocity run %d); worst rel "
      "objective %.2e, |du0| %.2e rad/s^2, multipliers %.2e relative\n",
      what, t.accepted, t.offered, t.accepted_box_only, t.accepted_prefix, t.accepted_run,
      t.worst_rel_objective, t.worst_du0, t.worst_multiplier);
}

TEST(MpcBoxFaceSolve, SaturatedInputsFromTheOptimumsFaceOneChangeAwayAndTheShiftedOptimum) {
  const OracleData& data = oracle();
  std::mt19937_64 rng(20261225);
  Tally exact_face, primal, dual, shifted_start;
  int box_only = 0, saturated = 0, shifted_box_only = 0, shifted_runs = 0;
  for (int n = 0; n < kCases && !::testing::Test::HasFailure(); ++n) {
    const Case c = random_case(rng, data);
    const Exact e = exact_solution(c);
    ASSERT_TRUE(e.solution.solved);
    const double a = data.qdd_max(c.joint);
    int at_bound = 0;
    for (int k = 0; k < kN; ++k) at_bound += std::fabs(e.solution.inputs(k)) >= a * (1 - 1e-12);
    box_only += !e.row_active;
    saturated += at_bound > 0;
    const HorizonRows none = HorizonRows::Zero();
    check_from(c, e, warm_from(e.solution.inputs, none), exact_face, "exact face");
    check_from(c, e, warm_from(perturbed_face(e, a, 0, 1), none), primal, "one bound short");
    check_from(c, e, warm_from(perturbed_face(e, a, 1, 0), none), dual, "one bound too many");
    const Exact e_next = check_one_step_later(c, e, shifted_start, "shifted optimum");
    shifted_box_only += !e_next.row_active;
    shifted_runs += e_next.run_only;
  }
  std::printf(
      "%d cases (%d with no state row active, %d with a saturated input; one step later %d "
      "velocity runs):\n",
      kCases, box_only, saturated, shifted_runs);
  print_tally("exact face", exact_face);
  print_tally("one bound short", primal);
  print_tally("one bound too many", dual);
  print_tally("shifted optimum", shifted_start);
  // The cases exercise both kinds (saturated inputs with and without an active row).
  EXPECT_GT(saturated, kCases / 2);
  EXPECT_GT(box_only, kCases / 4);
  EXPECT_GT(kCases - box_only, kCases / 20);
  // Never accepted where the optimum holds rows other than a position prefix or a velocity run;
  // from the optimum's own face every box-only problem is solved, and nearly all one change away
  // or from the shifted optimum (the method gives up after kMaxFaceChanges changes of the face);
  // one step later most runs are solved from the shifted optimum's multipliers.
  for (const Tally* t : {&exact_face, &primal, &dual, &shifted_start})
    EXPECT_EQ(t->accepted_other, 0);
  EXPECT_EQ(exact_face.accepted_box_only, box_only);
  EXPECT_GE(primal.accepted_box_only, 0.99 * box_only);
  EXPECT_GE(dual.accepted_box_only, 0.99 * box_only);
  EXPECT_GE(shifted_start.accepted_box_only, 0.95 * shifted_box_only);
  EXPECT_GT(shifted_runs, kCases / 20);
  EXPECT_GE(shifted_start.accepted_run, 0.8 * shifted_runs);
}

// A joint at (or up to 0.1 mrad inside) a position limit, moving up to 0.02 rad/s, with a
// reference 2-10 % beyond the limit: the optimum holds the first position rows on the limit.
Case held_case(std::mt19937_64& rng, const OracleData& data) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Case c;
  c.joint = static_cast<int>(rng() % kJoints);
  const double q_max = data.q_max(c.joint), side = unit(rng) > 0.0 ? 1.0 : -1.0;
  c.q0 = side * (q_max - 1e-4 * std::fabs(unit(rng)));
  c.qd0 = 0.02 * unit(rng);
  c.q_ref.setConstant(side * q_max * (1.06 + 0.04 * unit(rng)));
  c.qd_ref.setZero();
  c.u_ref.setZero();
  return c;
}

TEST(MpcBoxFaceSolve, JointHeldOnItsPositionLimitFromTheOptimumsFaceAndTheShiftedOptimum) {
  const OracleData& data = oracle();
  std::mt19937_64 rng(20261226);
  Tally exact_face, shifted_start;
  int prefix_optima = 0, shifted_prefix_optima = 0, other = 0;
  for (int n = 0; n < kHeldCases && !::testing::Test::HasFailure(); ++n) {
    const Case c = held_case(rng, data);
    const JointProblem p = build_joint_problem(c.joint, c.q0, c.qd0, c.q_ref, c.qd_ref, c.u_ref);
    if (p.softened) continue;  // moving out too fast to stop at the limit: not this case
    const Exact e = exact_solution(c);
    ASSERT_TRUE(e.solution.solved);
    prefix_optima += e.prefix_only;
    other += e.row_active && !e.prefix_only;
    check_from(c, e, warm_from(e.solution.inputs, e.y), exact_face, "held: exact face");
    const Exact e_next = check_one_step_later(c, e, shifted_start, "held: shifted optimum");
    shifted_prefix_optima += e_next.prefix_only;
  }
  std::printf(
      "%d held cases (%d optima hold a position prefix, %d other rows; one step later %d "
      "prefixes):\n",
      kHeldCases, prefix_optima, other, shifted_prefix_optima);
  print_tally("held: exact face", exact_face);
  print_tally("held: shifted optimum", shifted_start);
  EXPECT_GT(prefix_optima, kHeldCases / 3);
  EXPECT_EQ(exact_face.accepted_other, 0);
  EXPECT_EQ(shifted_start.accepted_other, 0);
  EXPECT_EQ(exact_face.accepted_prefix, prefix_optima);
  // Refused are mostly those whose previous optimum held other rows (not a prefix).
  EXPECT_GE(shifted_start.accepted_prefix, 0.85 * shifted_prefix_optima);
}

}  // namespace
}  // namespace needle::mpc::test
