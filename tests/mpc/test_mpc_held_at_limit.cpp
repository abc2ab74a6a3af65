// A joint held on its position limit: the reference the CLIK handed over when the target asked for
// more range than the joint has, before it locked such joints at rest 1 mrad inside the limit
// (and one any other reference source may). Its positions are clamped to the limit while its
// velocities and accelerations still point beyond it (the unclamped motion's), so the optimum
// presses the trajectory against the limit over much of the horizon with rows on and just
// inside it. Each step's solution is compared with the dense active-set reference
// (tests/mpc/dense_qp_reference), the plant (the MPC's own double integrator) must stay within
// the limit, and every solve must converge: before the solver's fixes here, 314 of 800
// controller cycles pressed against the limits reached the Newton cap (firmware/target/timing,
// the at-limits workload).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "firmware/mpc/tracking_mpc.hpp"
#include "firmware/robot/joint_limits.hpp"
#include "tests/mpc/dense_qp_reference.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"
#include "tests/mpc/oracle_joint_limits.hpp"

namespace needle::mpc::test {
namespace {

constexpr double kTs = kSamplePeriod_s;
constexpr double kPi = 3.14159265358979323846;
constexpr int kSteps = 1600;  // 8 s: two breaths
constexpr double kBreath_s = 4.0;
constexpr double kAmplitude_rad = 0.004;  // the unclamped motion swings 2 mrad beyond the limit
constexpr double kInside_rad = 0.002;     // its centre inside the limit

// The clamped reference of one joint over the horizon from time t_s: position min(s, q_max) on
// the limit's side, velocity and acceleration those of the unclamped s (as the CLIK gives them).
struct ClampedReference {
  HorizonPoints q, qd;
  HorizonInputs u;
};

ClampedReference clamped_reference(double q_max, double side, double t_s, double phase) {
  ClampedReference r;
  const double w = 2.0 * kPi / kBreath_s;
  for (int k = 0; k <= kHorizon; ++k) {
    const double t = t_s + k * kTs;
    const double s = side * (q_max - kInside_rad + kAmplitude_rad * std::sin(w * t + phase));
    r.q(k) = side > 0.0 ? std::fmin(s, q_max) : std::fmax(s, -q_max);
    r.qd(k) = side * kAmplitude_rad * w * std::cos(w * t + phase);
    if (k < kHorizon) r.u(k) = -side * kAmplitude_rad * w * w * std::sin(w * t + phase);
  }
  return r;
}

TEST(MpcHeldAtLimit, EverySolveConvergesToTheExactOptimumAndThePlantStaysInside) {
  const OracleData& data = oracle();
  const TrackingWeights weights;
  int constrained = 0, checked = 0, worst_newton = 0;
  double worst_rel = 0.0, worst_excess_rad = -INFINITY;
  for (int joint = 0; joint < kJoints; ++joint) {
    // The firmware's QP and the reference's limits (the oracle file's: the same to an ulp).
    const double q_max = generated::kPositionLimit_rad[joint];
    ASSERT_NEAR(q_max, data.q_max(joint), 1e-12);
    const double side = joint % 2 == 0 ? 1.0 : -1.0;
    const double phase = 0.7 * joint;
    const JointLimits limits = oracle_joint_limits(data, joint);
    double q = side * (q_max - kInside_rad), qd = 0.0;
    JointWarmStart warm;
    JointSolution sol;
    for (int step = 0; step < kSteps; ++step) {
      const ClampedReference r = clamped_reference(q_max, side, step * kTs, phase);
      const JointProblem problem = build_joint_problem(joint, q, qd, r.q, r.qd, r.u);
      solve_joint(problem, warm, sol);
      ASSERT_EQ(sol.status, SolveStatus::kConverged)
          << "joint " << joint << " step " << step << " q " << q << " qd " << qd << " newton "
          << sol.newton_iterations << " outer " << sol.outer_iterations;
      worst_newton = std::max(worst_newton, sol.newton_iterations);
      if (sol.newton_iterations > 0) ++constrained;
      if (step % 8 == 0) {  // the dense reference is slow: every 8th step
        // A state on the limit may be an ulp beyond it: the reference then widens the limits by
        // that much (the firmware's softening has the primal tolerance's slack).
        bool softened = false;
        const JointLimits soft = soften_for_braking(weights, q, qd, limits, softened);
        const DenseQp qp = build_dense_qp(weights, q, qd, r.q, r.qd, r.u, soft);
        const DenseQpSolution exact = solve_dense_qp(qp);
        ASSERT_TRUE(exact.solved) << "joint " << joint << " step " << step;
        const Eigen::VectorXd u = sol.inputs;
        const double v = 0.5 * u.dot(qp.hessian * u) + qp.linear.dot(u) + qp.constant;
        // As certified (V - V* <= 1e-7 V* + 1e-12), up to the reference's own error and the
        // rounding of 0.5 U'HU + f'U + c, which cancels to V ~ 1e-10 here (1e-12 floor, as in
        // test_mpc_randomised).
        const double reference_error = sol.multipliers.lpNorm<1>() * exact.max_violation +
                                       1e-13 * std::fabs(exact.objective) + 1e-12;
        const double rel = std::fabs(v - exact.objective) / std::fabs(exact.objective);
        EXPECT_LE(v - exact.objective, sol.suboptimality_bound + reference_error)
            << "joint " << joint << " step " << step;
        EXPECT_LE(std::fabs(v - exact.objective),
                  generated::kCertifiedRelativeSuboptimality * std::fabs(exact.objective) +
                      generated::kCertifiedAbsoluteSuboptimality + reference_error)
            << "joint " << joint << " step " << step;
        if (exact.objective > 1e-6) worst_rel = std::fmax(worst_rel, rel);  // above the floor
        ++checked;
      }
      shift_into_warm_start(sol, warm);
      q += kTs * qd + 0.5 * kTs * kTs * sol.inputs(0);
      qd += kTs * sol.inputs(0);
      worst_excess_rad = std::fmax(worst_excess_rad, std::fabs(q) - q_max);
    }
  }
  // The limit's slack in the supervisor's state check covers the rows' tolerance and rounding.
  EXPECT_LE(worst_excess_rad, robot::kStateCheckSlack);
  // Most steps must take the constrained path, or this tested the unconstrained check.
  EXPECT_GE(4 * constrained, kJoints * kSteps);
  std::printf(
      "%d joint solves, %d constrained, worst Newton steps %d; %d compared with the dense "
      "solver: worst relative objective (V* > 1e-6) %.3e; largest |q| - q_max %.3e rad\n",
      kJoints * kSteps, constrained, worst_newton, checked, worst_rel, worst_excess_rad);
}

}  // namespace
}  // namespace needle::mpc::test
