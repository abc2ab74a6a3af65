// The a-priori certificate of the fast gradient method (firmware/mpc/fast_gradient.hpp) on the
// input-box QP: (1) the generated iteration counts follow from the stated formula, written out
// here from the generated L, mu, N, a and eps; (2) the bound holds: after the certified number of
// steps every tested instance is within eps of the exact box-constrained optimum (independent
// dense active-set solver, state rows removed); (3) the bound is not vacuous: on a worst-case
// instance (start at the box corner along the slowest eigenvector of H, optimum at rest) the
// first step below eps comes late, a stated fraction of the certified count.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>
#include <vector>

#include "firmware/mpc/fast_gradient.hpp"
#include "firmware/mpc/qp_certificate.hpp"
#include "tests/mpc/dense_qp_reference.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"
#include "tests/support/alloc_counter.hpp"

namespace needle::mpc::test {
namespace {

const double kEps = generated::kFgmSuboptimality;

// V*_box of joint j by the independent solver (limits on the rows far away = box only).
double exact_box_optimum(int joint, double q0, double qd0, const HorizonPoints& q_ref,
                         const HorizonPoints& qd_ref, const HorizonInputs& u_ref) {
  JointLimits limits;
  limits.input_limit = oracle().qdd_max(joint);
  limits.position_limit_rad = Eigen::VectorXd::Constant(kHorizon, 1e9);
  limits.velocity_limit_rad_per_s = Eigen::VectorXd::Constant(kHorizon, 1e9);
  const DenseQpSolution exact =
      solve_dense_qp(build_dense_qp(TrackingWeights{}, q0, qd0, q_ref, qd_ref, u_ref, limits));
  EXPECT_TRUE(exact.solved);
  return exact.objective;
}

// First gradient step (1-based) whose iterate is within eps of v_star; 0 if none.
int first_step_within(const std::vector<double>& trace, double v_star, double eps) {
  for (std::size_t k = 0; k < trace.size(); ++k)
    if (trace[k] - v_star <= eps) return static_cast<int>(k) + 1;
  return 0;
}

TEST(MpcFgmCertificate, GeneratedCountsFollowTheStatedBound) {
  const double l = generated::kHessianLipschitz, mu = generated::kHessianStrongConvexity;
  // L and mu themselves, from the Hessian of the independently built dense QP.
  const DenseQp qp = build_dense_qp(
      TrackingWeights{}, 0.0, 0.0, Eigen::VectorXd::Zero(kHorizon + 1),
      Eigen::VectorXd::Zero(kHorizon + 1), Eigen::VectorXd::Zero(kHorizon),
      JointLimits{1.0, Eigen::VectorXd::Ones(kHorizon), Eigen::VectorXd::Ones(kHorizon),
                  Eigen::VectorXd(), Eigen::VectorXd()});
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(qp.hessian);
  EXPECT_NEAR(eig.eigenvalues()(0), mu, 1e-9 * mu);
  EXPECT_NEAR(eig.eigenvalues()(kHorizon - 1), l, 1e-9 * l);
  EXPECT_NEAR(generated::kFgmMomentum,
              (std::sqrt(l) - std::sqrt(mu)) / (std::sqrt(l) + std::sqrt(mu)), 1e-15);
  for (int j = 0; j < kJoints; ++j) {
    const double a = oracle().qdd_max(j);
    const double initial = 0.5 * l * 4.0 * kHorizon * a * a;  // L/2 D^2
    const int k = generated::kFgmCertifiedIterations[j];
    // Smallest count: the bound holds at k and fails at k - 1.
    EXPECT_LE(initial * std::pow(1.0 - std::sqrt(mu / l), k - 1), kEps) << "joint " << j;
    EXPECT_GT(initial * std::pow(1.0 - std::sqrt(mu / l), k - 2), kEps) << "joint " << j;
    EXPECT_LE(k, generated::kFgmCertifiedIterationsMax);
  }
}

TEST(MpcFgmCertificate, CertifiedCountReachesToleranceOnOracleAndRandomInstances) {
  const OracleData& data = oracle();
  std::mt19937_64 rng(7);
  int expected = 0;
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int checked = 0, worst_needed = 0;
  double worst_ratio = 0.0;
  for (const OracleScenario& sc : data.scenarios) {
    for (std::size_t s = 0; s < sc.steps.size(); s += 40) {  // 10 steps per scenario x 7 joints
      const OracleStep& st = sc.steps[s];
      expected += kJoints;
      for (int j = 0; j < kJoints; ++j) {
        const JointProblem p = build_joint_problem(j, st.x(j), st.x(kJoints + j), st.xr.col(j),
                                                   st.xr.col(kJoints + j), st.ur.col(j));
        const double v_star = exact_box_optimum(j, st.x(j), st.x(kJoints + j), st.xr.col(j),
                                                st.xr.col(kJoints + j), st.ur.col(j));
        // Random start anywhere in the box (the certificate is for any start).
        HorizonInputs start;
        for (int k = 0; k < kHorizon; ++k) start(k) = p.input_limit * unit(rng);
        const int iterations = generated::kFgmCertifiedIterations[j];
        std::vector<double> trace(static_cast<std::size_t>(iterations));
        FgmResult r;
        solve_box_qp_fgm(p, start, iterations, r, trace.data());
        // Rounding: V is evaluated to ~1e-15 of its size.
        EXPECT_LE(r.objective - v_star, kEps + 1e-13 * std::fabs(v_star))
            << sc.name << " k=" << st.k << " joint " << j;
        const int needed = first_step_within(trace, v_star, kEps + 1e-13 * std::fabs(v_star));
        worst_needed = std::max(worst_needed, needed);
        worst_ratio = std::fmax(worst_ratio, static_cast<double>(needed) / iterations);
        ++checked;
      }
    }
  }
  std::printf(
      "FGM on %d oracle box QPs from random starts: worst %d gradient steps to eps = %.1e (%.2f of "
      "the "
      "certified count, max %d)\n",
      checked, worst_needed, kEps, worst_ratio, generated::kFgmCertifiedIterationsMax);
  EXPECT_EQ(checked, expected);
  EXPECT_GT(checked, 100);
}

TEST(MpcFgmCertificate, WorstCaseInstanceNeedsCloseToTheBound) {
  // Optimum at rest (x_0 = 0, reference 0: U* = 0, V* = 0, unconstrained and inside the box);
  // start at the box corner of the slowest eigenvector of H (the highest-frequency input pattern,
  // barely seen by the position weight), the direction on which the FGM contracts most slowly.
  const DenseQp qp = build_dense_qp(
      TrackingWeights{}, 0.0, 0.0, Eigen::VectorXd::Zero(kHorizon + 1),
      Eigen::VectorXd::Zero(kHorizon + 1), Eigen::VectorXd::Zero(kHorizon),
      JointLimits{1.0, Eigen::VectorXd::Ones(kHorizon), Eigen::VectorXd::Ones(kHorizon),
                  Eigen::VectorXd(), Eigen::VectorXd()});
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(qp.hessian);
  const Eigen::VectorXd slowest = eig.eigenvectors().col(0);
  int joint = 0;  // the joint with the largest certified count (largest box)
  for (int j = 1; j < kJoints; ++j)
    if (generated::kFgmCertifiedIterations[j] > generated::kFgmCertifiedIterations[joint])
      joint = j;
  const JointProblem p = build_joint_problem(joint, 0.0, 0.0, HorizonPoints::Zero(),
                                             HorizonPoints::Zero(), HorizonInputs::Zero());
  // Two starts: the corner of the eigenvector's sign pattern, and the eigenvector itself scaled
  // into the box (pure slowest mode); the later of the two counts.
  const int iterations = generated::kFgmCertifiedIterations[joint];
  int needed = 0;
  for (int variant = 0; variant < 2; ++variant) {
    HorizonInputs start;
    for (int k = 0; k < kHorizon; ++k)
      start(k) = variant == 0 ? (slowest(k) >= 0.0 ? p.input_limit : -p.input_limit)
                              : p.input_limit * slowest(k) / slowest.cwiseAbs().maxCoeff();
    std::vector<double> trace(static_cast<std::size_t>(iterations));
    FgmResult r;
    solve_box_qp_fgm(p, start, iterations, r, trace.data());
    const int n = first_step_within(trace, 0.0, kEps);  // V* = 0
    ASSERT_GT(n, 0) << "the certified count did not reach eps";
    needed = std::max(needed, n);
  }
  std::printf(
      "worst-case instance (joint %d): %d gradient steps to eps = %.1e, certified %d (%.2f)\n",
      joint, needed, kEps, iterations, static_cast<double>(needed) / iterations);
  ASSERT_GT(needed, 0) << "the certified count did not reach eps";
  EXPECT_LE(needed, iterations);
  // Measured 0.37 of the count (1400 of 3790). The bound's known slack on a quadratic: the
  // objective of the slowest mode contracts by (1 - sqrt(mu/L))^2 per step where the theorem states
  // (1 - sqrt(mu/L)), and its initial term is L/2 D^2 where this start has ~mu/2 D^2 / 4. Asserted
  // >= 1/3: a count more than 3x the need of this instance fails (e.g. a wrong kappa or eps).
  EXPECT_GE(static_cast<double>(needed) / iterations, 1.0 / 3.0);
}

TEST(MpcFgmCertificate, CertificateAndFgmAllocateNothing) {
  const OracleStep& st = oracle().scenarios[2].steps[200];  // near-limit: rows active
  const JointProblem p = build_joint_problem(1, st.x(1), st.x(kJoints + 1), st.xr.col(1),
                                             st.xr.col(kJoints + 1), st.ur.col(1));
  JointSolution sol;
  FgmResult r;
  needle::test::AllocationGuard guard;
  solve_joint(p, JointWarmStart{}, sol);
  const QpCertificate c = certify_solution(p, sol.inputs, sol.multipliers);
  solve_box_qp_fgm(p, HorizonInputs::Zero(), generated::kFgmCertifiedIterations[1], r);
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_TRUE(certificate_accepts(c, sol.objective));
}

}  // namespace
}  // namespace needle::mpc::test
