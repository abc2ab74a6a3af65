#include "firmware/clik/clik_horizon.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "firmware/clik/damped_least_squares.hpp"
#include "firmware/clik/target_motion.hpp"
#include "firmware/robot/kinematics.hpp"
#include "firmware/robot/pose.hpp"

namespace needle::clik {

namespace {

constexpr double kTs = kSamplePeriod_s;

// The CLIK right-hand side f(q, t_k) and what it reports about point k.
struct PointEvaluation {
  JointVector qd_rad_s;
  double position_error_m;
  double orientation_error_rad;
  double min_singular_value;
  bool singular_value_exact;
  double damping;
  double linear_shortfall_m_s;
  double angular_shortfall_rad_s;
  bool velocity_scaled;
  int locked_joints;
};

// Joints held at their reference limits: +1 at the upper, -1 at the lower, 0 free.
using JointLocks = std::array<signed char, kJoints>;

// Which side's reference limit q_j is at or beyond (0: inside).
signed char limit_side(const ClikParameters& p, const JointVector& q, int j) {
  const double limit = p.limits.position_rad(j) - p.position_limit_margin_rad;
  return q(j) >= limit ? 1 : (q(j) <= -limit ? -1 : 0);
}

Eigen::Vector3d saturated(const Eigen::Vector3d& v, double max_norm) {
  const double norm = v.norm();
  return norm > max_norm ? Eigen::Vector3d(v * (max_norm / norm)) : v;
}

// The damped least-squares velocity with the joints at their reference limits locked.
// A joint at (or past) its reference limit that would move outwards is locked: its column
// leaves the Jacobian, its velocity is zero and the other joints take over the task. The
// reference then holds the joint at rest there, which the MPC's integrator chain can follow
// (a clamped position with an outward velocity it cannot). An active set on the bounds of the
// least-squares problem, started from the previous point's locks (the same joints, as a rule):
// a free joint moving outwards is locked; a lock carried over whose descent direction
// z_j + J_j^T y points inwards is freed, in the first pass only. The damping depends on the
// set (a rank-deficient J' takes the full damping), so a set's optimum need not agree with its
// neighbour's and free-lock-free could cycle; after the first pass the set only grows, so at
// most kJoints + 1 solves.
DampedSolution solve_with_locks(const ClikParameters& p, const JointVector& q,
                                const robot::Jacobian& full_jacobian, const CartesianVector& r,
                                const JointVector& z, SingularValue mode, JointLocks& locks,
                                int& locked_joints) {
  for (int j = 0; j < kJoints; ++j)
    if (locks[j] != 0 && limit_side(p, q, j) != locks[j]) locks[j] = 0;
  DampedSolution solution;
  for (int pass = 0; pass <= kJoints; ++pass) {
    locked_joints = 0;
    for (int j = 0; j < kJoints; ++j) locked_joints += locks[j] != 0 ? 1 : 0;
    if (locked_joints == 0) {
      solution = solve_damped_least_squares(full_jacobian, r, z, p.singular_value_threshold,
                                            p.max_damping, mode);
    } else {
      robot::Jacobian jacobian = full_jacobian;
      JointVector z_free = z;
      for (int j = 0; j < kJoints; ++j) {
        if (locks[j] == 0) continue;
        jacobian.col(j).setZero();
        z_free(j) = 0.0;
      }
      solution = solve_damped_least_squares(jacobian, r, z_free, p.singular_value_threshold,
                                            p.max_damping, mode, kJoints - locked_joints);
    }
    bool changed = false;
    for (int j = 0; j < kJoints; ++j) {
      if (locks[j] != 0) {
        if (pass > 0) continue;
        const double would = z(j) + full_jacobian.col(j).dot(solution.task_multiplier);
        if (would * locks[j] <= 0.0) {
          locks[j] = 0;
          changed = true;
        }
      } else {
        const signed char side = limit_side(p, q, j);
        if (side != 0 && solution.qd_rad_s(j) * side > 0.0) {
          locks[j] = side;
          changed = true;
        }
      }
    }
    if (!changed) break;
  }
  return solution;
}

PointEvaluation evaluate(const ClikParameters& p, const JointVector& q,
                         const CartesianReference& reference, const PathSample& path,
                         SingularValue mode, JointLocks& locks) {
  const robot::ToolKinematics kinematics = robot::tool_kinematics(q, p.flange_to_tool);
  const robot::Jacobian& full_jacobian = kinematics.geometric_jacobian;
  const Eigen::Vector3d position_error = reference.position_m - kinematics.pose.position_m;
  const Eigen::Vector3d orientation_error =
      robot::orientation_error_rad(reference.rotation, kinematics.pose.rotation);

  CartesianVector r;
  r.head<3>() = reference.velocity_m_s +
                p.position_gain_1_s * saturated(position_error, p.max_position_error_m);
  r.tail<3>() = reference.angular_velocity_rad_s +
                p.orientation_gain_1_s * saturated(orientation_error, p.max_orientation_error_rad);
  const JointVector z = path.qd_rad_s + p.nullspace_posture_gain_1_s * (path.q_rad - q);

  int locked_joints = 0;
  const DampedSolution solution =
      solve_with_locks(p, q, full_jacobian, r, z, mode, locks, locked_joints);

  PointEvaluation evaluation;
  evaluation.qd_rad_s = solution.qd_rad_s;
  evaluation.position_error_m = position_error.norm();
  evaluation.orientation_error_rad = orientation_error.norm();
  evaluation.min_singular_value = solution.min_singular_value;
  evaluation.singular_value_exact = solution.singular_value_exact;
  evaluation.damping = solution.damping;
  evaluation.velocity_scaled = false;
  evaluation.locked_joints = locked_joints;
  CartesianVector shortfall = solution.shortfall;

  // Keep the direction, scale the magnitude into the velocity limits (never clip one joint:
  // that would bend the Cartesian direction).
  double ratio = 0.0;
  for (int j = 0; j < kJoints; ++j) {
    const double r_j = std::abs(evaluation.qd_rad_s(j)) / p.limits.velocity_rad_s(j);
    ratio = r_j > ratio ? r_j : ratio;
  }
  if (ratio > 1.0) {
    evaluation.qd_rad_s /= ratio;
    evaluation.velocity_scaled = true;
    shortfall = r - full_jacobian * evaluation.qd_rad_s;  // locked joints: qd_j = 0
  }
  evaluation.linear_shortfall_m_s = shortfall.head<3>().norm();
  evaluation.angular_shortfall_rad_s = shortfall.tail<3>().norm();
  return evaluation;
}

// Holds q_next inside the reference limits (position limit - margin), except where q was
// already beyond them: there it may not move further out, and never past the position limit.
bool clamp_to_position_limits(const ClikParameters& p, const JointVector& q, JointVector& q_next) {
  bool clamped = false;
  for (int j = 0; j < kJoints; ++j) {
    const double hard = p.limits.position_rad(j);
    const double reference = hard - p.position_limit_margin_rad;
    const double upper = std::fmin(hard, std::fmax(reference, q(j)));
    const double lower = std::fmax(-hard, std::fmin(-reference, q(j)));
    if (q_next(j) > upper) {
      q_next(j) = upper;
      clamped = true;
    } else if (q_next(j) < lower) {
      q_next(j) = lower;
      clamped = true;
    }
  }
  return clamped;
}

void record(int k, const PointEvaluation& e, HorizonDiagnostics& d) {
  const auto i = static_cast<std::size_t>(k);
  d.position_error_m[i] = e.position_error_m;
  d.orientation_error_rad[i] = e.orientation_error_rad;
  d.min_singular_value[i] = e.min_singular_value;
  d.damping[i] = e.damping;
  d.max_position_error_m = std::fmax(d.max_position_error_m, e.position_error_m);
  d.max_orientation_error_rad = std::fmax(d.max_orientation_error_rad, e.orientation_error_rad);
  if (e.singular_value_exact)
    d.smallest_singular_value = std::fmin(d.smallest_singular_value, e.min_singular_value);
  d.max_damping = std::fmax(d.max_damping, e.damping);
  d.max_linear_velocity_shortfall_m_s =
      std::fmax(d.max_linear_velocity_shortfall_m_s, e.linear_shortfall_m_s);
  d.max_angular_velocity_shortfall_rad_s =
      std::fmax(d.max_angular_velocity_shortfall_rad_s, e.angular_shortfall_rad_s);
  d.damped = d.damped || e.damping > 0.0;
  d.velocity_scaled = d.velocity_scaled || e.velocity_scaled;
  d.max_locked_joints = std::max(d.max_locked_joints, e.locked_joints);
}

HorizonDiagnostics empty_diagnostics() {
  HorizonDiagnostics d{};
  d.smallest_singular_value = 1e300;
  return d;
}

bool finite_and_within(const Eigen::Vector3d& v, double max_norm) {
  return v.allFinite() && v.norm() <= max_norm;
}

}  // namespace

bool is_valid_path_window(const ClikParameters& p, const PathWindow& path) {
  for (const PathSample& s : path) {
    if (!robot::check_position(p.limits, s.q_rad).ok()) return false;
    if (!s.qd_rad_s.allFinite() || !s.qdd_rad_s2.allFinite()) return false;
    if (!s.tool_velocity_m_s.allFinite() || !s.tool_angular_velocity_rad_s.allFinite())
      return false;
    if (!robot::is_valid_pose(robot::Pose{s.tool_rotation, s.tool_position_m},
                              p.rotation_orthonormality_tolerance))
      return false;
  }
  return true;
}

bool is_valid_motion(const ClikParameters& p, const PredictedTargetMotion& motion) {
  for (int k = 0; k < kHorizonPoints; ++k) {
    const Eigen::Matrix<double, 1, 6> mean = motion.mean.row(k);
    const Eigen::Matrix<double, 1, 6> rate = motion.rate.row(k);
    if (!finite_and_within(mean.head<3>().transpose(), p.max_target_displacement_m)) return false;
    if (!finite_and_within(mean.tail<3>().transpose(), p.max_target_rotation_rad)) return false;
    if (!finite_and_within(rate.head<3>().transpose(), p.max_target_speed_m_s)) return false;
    if (!finite_and_within(rate.tail<3>().transpose(), p.max_target_rotation_rate_rad_s))
      return false;
  }
  return true;
}

ClikStatus generate_horizon(const ClikParameters& p, const JointVector& q_start,
                            const PathWindow& path, const PredictedTargetMotion& motion,
                            HorizonReference& reference, HorizonDiagnostics& diagnostics) {
  if (!is_valid(p) || !robot::check_position(p.limits, q_start).ok() ||
      !is_valid_path_window(p, path) || !is_valid_motion(p, motion)) {
    return ClikStatus::kInvalidInput;
  }

  std::array<CartesianReference, kHorizonPoints> targets;
  for (int k = 0; k < kHorizonPoints; ++k) {
    targets[static_cast<std::size_t>(k)] =
        compose_reference(path[static_cast<std::size_t>(k)], p.goal_position_m,
                          motion.mean.row(k).transpose(), motion.rate.row(k).transpose());
  }

  HorizonDiagnostics d = empty_diagnostics();
  JointVector q = q_start;
  // sigma_min exactly at the first and last point (and wherever damping is needed).
  JointLocks locks{};
  PointEvaluation current = evaluate(p, q, targets[0], path[0], SingularValue::kExact, locks);
  record(0, current, d);
  reference.q_rad.row(0) = q.transpose();
  reference.qd_rad_s.row(0) = current.qd_rad_s.transpose();

  for (int k = 0; k < kHorizonSteps; ++k) {
    const auto next = static_cast<std::size_t>(k + 1);
    JointVector q_next = q + kTs * current.qd_rad_s;
    JointLocks predicted_locks = locks;
    for (int pass = 0; pass < p.corrector_iterations; ++pass) {
      const PointEvaluation predicted = evaluate(p, q_next, targets[next], path[next],
                                                 SingularValue::kWhenDamped, predicted_locks);
      q_next = q + (0.5 * kTs) * (current.qd_rad_s + predicted.qd_rad_s);
    }
    d.position_clamped = clamp_to_position_limits(p, q, q_next) || d.position_clamped;
    const SingularValue mode =
        k + 1 == kHorizonSteps ? SingularValue::kExact : SingularValue::kWhenDamped;
    locks = predicted_locks;
    const PointEvaluation following = evaluate(p, q_next, targets[next], path[next], mode, locks);
    record(k + 1, following, d);

    const JointVector model_gap =
        q_next - q - (0.5 * kTs) * (current.qd_rad_s + following.qd_rad_s);
    d.model_residual_rad = std::fmax(d.model_residual_rad, model_gap.cwiseAbs().maxCoeff());
    reference.q_rad.row(k + 1) = q_next.transpose();
    reference.qd_rad_s.row(k + 1) = following.qd_rad_s.transpose();
    reference.qdd_rad_s2.row(k) = ((following.qd_rad_s - current.qd_rad_s) / kTs).transpose();
    q = q_next;
    current = following;
  }

  diagnostics = d;
  const bool limited = d.position_clamped || d.max_locked_joints > 0;
  return (d.damped || d.velocity_scaled || limited) ? ClikStatus::kAccuracyLoss : ClikStatus::kOk;
}

HorizonGenerator::HorizonGenerator(const ClikParameters& parameters) : parameters_(parameters) {}

bool HorizonGenerator::reset(const JointVector& q_start) {
  started_ = false;
  has_previous_ = false;
  if (!robot::check_position(parameters_.limits, q_start).ok()) return false;
  next_start_q_rad_ = q_start;
  started_ = true;
  return true;
}

ClikStatus HorizonGenerator::generate(const PathWindow& path, const PredictedTargetMotion& motion,
                                      HorizonReference& reference,
                                      HorizonDiagnostics& diagnostics) {
  if (!started_) return ClikStatus::kNotStarted;
  const ClikStatus status =
      generate_horizon(parameters_, next_start_q_rad_, path, motion, reference, diagnostics);
  if (status == ClikStatus::kInvalidInput) return status;

  const CartesianReference reference0 =
      compose_reference(path[0], parameters_.goal_position_m, motion.mean.row(0).transpose(),
                        motion.rate.row(0).transpose());
  if (has_previous_) {
    diagnostics.start_jump_q_rad =
        (reference.q_rad.row(0).transpose() - next_start_q_rad_).cwiseAbs().maxCoeff();
    diagnostics.start_jump_qd_rad_s =
        (reference.qd_rad_s.row(0).transpose() - previous_qd1_rad_s_).cwiseAbs().maxCoeff();
    diagnostics.start_reference_change_m =
        (reference0.position_m - previous_reference1_.position_m).norm();
    diagnostics.start_reference_change_rad =
        robot::orientation_error_rad(reference0.rotation, previous_reference1_.rotation).norm();
  }
  next_start_q_rad_ = reference.q_rad.row(1).transpose();
  previous_qd1_rad_s_ = reference.qd_rad_s.row(1).transpose();
  previous_reference1_ =
      compose_reference(path[1], parameters_.goal_position_m, motion.mean.row(1).transpose(),
                        motion.rate.row(1).transpose());
  has_previous_ = true;
  return status;
}

}  // namespace needle::clik
