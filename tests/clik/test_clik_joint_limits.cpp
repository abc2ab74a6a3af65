// A joint at its reference limit (position limit - ClikParameters::position_limit_margin_rad):
// held at rest there while the other six joints keep the tool on the reference, released when
// the task turns it inwards, never pulled in from inside the margin.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <cstdio>

#include "firmware/clik/damped_least_squares.hpp"
#include "firmware/robot/kinematics.hpp"
#include "tests/clik/clik_test_helpers.hpp"

namespace needle::clik::test {
namespace {

// The tip held on a goal while the target moves: every path sample at q_hold, the motion taken
// relative to its value at t0, so q_hold lies exactly on the composed reference at point 0 (no
// transient) and the path stays inside any limit that q_hold is inside.
struct FreeHorizon {
  ClikParameters parameters;
  PathWindow window;
  PredictedTargetMotion motion;
  robot::JointVector q0_rad;
  HorizonReference reference;
  HorizonDiagnostics diagnostics;
};

FreeHorizon free_horizon() {
  FreeHorizon f;
  f.q0_rad << 0.2, 0.6, 0.3, -1.3, 0.2, 1.2, 0.3;
  f.parameters.flange_to_tool =
      robot::Pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.15)};
  f.parameters.goal_position_m = robot::tool_pose(f.q0_rad, f.parameters.flange_to_tool).position_m;
  f.window = held_window(f.q0_rad, f.parameters.flange_to_tool);
  SinusoidalMotion breathing;
  breathing.scale = 2.0;  // 20 mm, 31 mm/s at its fastest: the joints move by mrad per horizon
  breathing.fill(1.0, f.motion);
  const Eigen::Matrix<double, 1, 6> start = f.motion.mean.row(0);
  for (int k = 0; k < kHorizonPoints; ++k) f.motion.mean.row(k) -= start;
  EXPECT_EQ(
      generate_horizon(f.parameters, f.q0_rad, f.window, f.motion, f.reference, f.diagnostics),
      ClikStatus::kOk);
  return f;
}

// Smallest singular value of the tool Jacobian at q without joint j's column.
double sigma_min_without(const FreeHorizon& f, int j) {
  robot::Jacobian jacobian = robot::geometric_jacobian(f.q0_rad, f.parameters.flange_to_tool);
  jacobian.col(j).setZero();
  return Eigen::JacobiSVD<robot::Jacobian>(jacobian).singularValues()(kCartesianDof - 1);
}

// The joint the free horizon moves most, by more than 1 mrad, away from 0 (outwards) or
// towards 0 (inwards), so a symmetric limit can sit on the side it moves to or comes from, and
// whose six companions keep the Jacobian's rank with margin (sigma_min > 2x the damping
// threshold); -1 if none.
struct MovingJoint {
  int joint = -1;
  double side = 0.0;  // sign of q0: the limit that matters
  double move_rad = 0.0;
};
MovingJoint moving_joint(const FreeHorizon& f, bool outwards) {
  MovingJoint m;
  for (int j = 0; j < kJoints; ++j) {
    const double move = f.reference.q_rad(kHorizonSteps, j) - f.reference.q_rad(0, j);
    const double side = f.q0_rad(j) > 0.0 ? 1.0 : -1.0;
    if ((move * side > 0.0) != outwards || std::abs(f.q0_rad(j)) < 0.01) continue;
    if (sigma_min_without(f, j) < 2.0 * f.parameters.singular_value_threshold) continue;
    if (std::abs(move) > m.move_rad) m = MovingJoint{j, side, std::abs(move)};
  }
  EXPECT_GT(m.move_rad, 1e-3);
  return m;
}

// Symmetric limits whose reference limit for joint m.joint lies offset_rad beyond |q0|
// (negative: q0 already inside the margin).
ClikParameters with_reference_limit(const FreeHorizon& f, const MovingJoint& m, double offset_rad) {
  ClikParameters p = f.parameters;
  p.limits.position_rad(m.joint) =
      std::abs(f.q0_rad(m.joint)) + offset_rad + p.position_limit_margin_rad;
  return p;
}

double worst_tool_error_m(const HorizonDiagnostics& d) {
  double worst = 0.0;
  for (int k = 1; k < kHorizonPoints; ++k)
    worst = std::fmax(worst, d.position_error_m[static_cast<std::size_t>(k)]);
  return worst;
}

TEST(ClikJointLimits, JointPushedOutwardsIsHeldAndTheOthersKeepTheTool) {
  const FreeHorizon f = free_horizon();
  const MovingJoint m = moving_joint(f, true);
  ASSERT_GE(m.joint, 0);
  // The reference limit a third of the way into the free motion: reached inside the horizon.
  const ClikParameters p = with_reference_limit(f, m, m.move_rad / 3.0);
  const double reference_limit =
      m.side * (p.limits.position_rad(m.joint) - p.position_limit_margin_rad);

  HorizonReference held;
  HorizonDiagnostics d;
  ASSERT_EQ(generate_horizon(p, f.q0_rad, f.window, f.motion, held, d), ClikStatus::kAccuracyLoss);
  EXPECT_EQ(d.max_locked_joints, 1);
  int held_points = 0;
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double q = held.q_rad(k, m.joint);
    EXPECT_LE(m.side * q, m.side * reference_limit) << "point " << k;
    if (q == reference_limit) {
      ++held_points;
      EXPECT_EQ(held.qd_rad_s(k, m.joint), 0.0) << "point " << k;  // at rest on the limit
    }
  }
  EXPECT_GE(held_points, kHorizonPoints / 2);
  // Six joints still span the task away from a singularity: the tool stays on the reference as
  // well as it does with all seven free (the limit moves the elbow, not the tip).
  const double free_error = worst_tool_error_m(f.diagnostics);
  const double held_error = worst_tool_error_m(d);
  std::printf("joint %d held on its limit at %d of %d points: tool error %.3e m (free %.3e m)\n",
              m.joint, held_points, kHorizonPoints, held_error, free_error);
  EXPECT_LE(held_error, 1e-6);
  // The chain q_{k+1} = q_k + Ts/2 (qd_k + qd_{k+1}) breaks only next to the step onto the
  // limit: there the trapezoid mixes velocities from either side of the lock (the position
  // stops short, the others change pace), so each gap is at most Ts/2 * 2 max |qd|.
  const double fastest = held.qd_rad_s.cwiseAbs().maxCoeff();
  EXPECT_LE(d.model_residual_rad, kSamplePeriod_s * fastest);
  int broken_steps = 0;
  for (int k = 0; k < kHorizonSteps; ++k) {
    const robot::JointVector gap =
        held.q_rad.row(k + 1) - held.q_rad.row(k) -
        0.5 * kSamplePeriod_s * (held.qd_rad_s.row(k) + held.qd_rad_s.row(k + 1));
    if (gap.cwiseAbs().maxCoeff() > 10.0 * f.diagnostics.model_residual_rad + 1e-12) ++broken_steps;
  }
  std::printf("model residual %.3e rad at %d steps (free %.3e rad)\n", d.model_residual_rad,
              broken_steps, f.diagnostics.model_residual_rad);
  EXPECT_LE(broken_steps, 2);
}

// The horizon from q0 half a margin beyond joint m's reference limit (inside the margin).
ClikStatus start_inside_margin(const FreeHorizon& f, const MovingJoint& m,
                               HorizonReference& reference, HorizonDiagnostics& d) {
  const ClikParameters p =
      with_reference_limit(f, m, -0.5 * f.parameters.position_limit_margin_rad);
  return generate_horizon(p, f.q0_rad, f.window, f.motion, reference, d);
}

TEST(ClikJointLimits, JointInsideTheMarginMovingInwardsIsFree) {
  const FreeHorizon f = free_horizon();
  const MovingJoint m = moving_joint(f, false);  // the limit on the side it moves away from
  ASSERT_GE(m.joint, 0);
  HorizonReference inwards;
  HorizonDiagnostics d;
  ASSERT_EQ(start_inside_margin(f, m, inwards, d), ClikStatus::kOk);
  EXPECT_EQ(d.max_locked_joints, 0);
  EXPECT_TRUE(inwards.q_rad == f.reference.q_rad);  // exactly the free horizon
}

TEST(ClikJointLimits, JointInsideTheMarginMovingOutwardsStaysWhereItIs) {
  const FreeHorizon f = free_horizon();
  const MovingJoint m = moving_joint(f, true);
  ASSERT_GE(m.joint, 0);
  HorizonReference held;
  HorizonDiagnostics d;
  ASSERT_EQ(start_inside_margin(f, m, held, d), ClikStatus::kAccuracyLoss);
  for (int k = 0; k < kHorizonPoints; ++k) {
    EXPECT_EQ(held.q_rad(k, m.joint), f.q0_rad(m.joint)) << "point " << k;  // not pulled in
    EXPECT_EQ(held.qd_rad_s(k, m.joint), 0.0) << "point " << k;
  }
  EXPECT_LE(worst_tool_error_m(d), 1e-6);
}

TEST(ClikJointLimits, ZeroedColumnsGiveTheSameSolutionWithoutTheEigenvalues) {
  // Two joints locked: rank 5, sigma_min = 0. The caller's column count skips the eigenvalue
  // solve; the result must match the one that computes it.
  robot::JointVector q;
  q << 0.1, 0.6, -0.2, -1.3, 0.3, 1.2, 0.4;
  const robot::Pose tool{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.2)};
  robot::Jacobian j = robot::geometric_jacobian(q, tool);
  j.col(1).setZero();
  j.col(4).setZero();
  CartesianVector r;
  r << 0.01, -0.02, 0.005, 0.1, 0.0, -0.05;
  robot::JointVector z = robot::JointVector::Constant(0.01);
  z(1) = z(4) = 0.0;
  const DampedSolution counted =
      solve_damped_least_squares(j, r, z, 0.04, 0.04, SingularValue::kWhenDamped, 5);
  const DampedSolution computed = solve_damped_least_squares(j, r, z, 0.04, 0.04);
  EXPECT_EQ(counted.min_singular_value, 0.0);
  EXPECT_LE(computed.min_singular_value, 1e-7);
  EXPECT_LE((counted.qd_rad_s - computed.qd_rad_s).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(counted.qd_rad_s(1), 0.0);
  EXPECT_EQ(counted.qd_rad_s(4), 0.0);
  // qd = z + J^T y, and r - J qd = lambda^2 y.
  EXPECT_LE((counted.qd_rad_s - z - j.transpose() * counted.task_multiplier).norm(), 1e-14);
  EXPECT_LE((r - j * counted.qd_rad_s - 0.04 * 0.04 * counted.task_multiplier).norm(), 1e-14);
}

}  // namespace
}  // namespace needle::clik::test
