#include "codegen/path/inverse_kinematics.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "firmware/robot/joint_limits.hpp"
#include "firmware/robot/kinematics.hpp"

namespace needle::path {

namespace {
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

Vector6 pose_error(const robot::Pose& target, const robot::Pose& actual) {
  Vector6 e;
  e.head<3>() = target.position_m - actual.position_m;
  e.tail<3>() = robot::orientation_error_rad(target.rotation, actual.rotation);
  return e;
}

double surrogate_criterion(const robot::JointVector& q, const robot::Pose& tool) {
  const robot::Jacobian j = robot::geometric_jacobian(q, tool);
  const double det = (j * j.transpose()).determinant();
  const robot::JointVector& limit = robot::lbr_med7_limits().position_rad;
  const double spread = q.cwiseQuotient(limit).squaredNorm() / kJoints;
  return std::log(std::max(det, 1e-300)) - 4.0 * spread;
}
}  // namespace

IkResult solve_pose_ik(const robot::Pose& target, const robot::JointVector& seed,
                       const robot::Pose& tool, int max_iterations) {
  IkResult result;
  robot::JointVector q = seed;
  double lambda = 1e-3;
  robot::ToolKinematics kinematics = robot::tool_kinematics(q, tool);
  Vector6 e = pose_error(target, kinematics.pose);
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    if (e.head<3>().norm() <= 1e-10 && e.tail<3>().norm() <= 1e-10) {
      result.converged = true;
      break;
    }
    const robot::Jacobian& j = kinematics.geometric_jacobian;
    const Matrix6 a = j * j.transpose() + lambda * lambda * Matrix6::Identity();
    robot::JointVector dq = j.transpose() * a.ldlt().solve(e);
    const double step = dq.cwiseAbs().maxCoeff();
    if (step > 0.2) dq *= 0.2 / step;  // trust region: stay on one IK branch
    const robot::JointVector q_try = q + dq;
    const robot::ToolKinematics k_try = robot::tool_kinematics(q_try, tool);
    const Vector6 e_try = pose_error(target, k_try.pose);
    if (e_try.norm() < e.norm()) {
      q = q_try;
      kinematics = k_try;
      e = e_try;
      lambda = std::max(lambda * 0.3, 1e-6);
    } else {
      lambda = std::min(lambda * 10.0, 1.0);
    }
  }
  result.q_rad = q;
  result.position_error_m = e.head<3>().norm();
  result.orientation_error_rad = e.tail<3>().norm();
  return result;
}

double min_singular_value(const robot::JointVector& q, const robot::Pose& tool) {
  const robot::Jacobian j = robot::geometric_jacobian(q, tool);
  // Squared singular values = eigenvalues of J J^T (ascending); cheaper than an SVD.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(j * j.transpose(),
                                                                         Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(eigen.eigenvalues()(0), 0.0));
}

double joint_limit_distance(const robot::JointVector& q) {
  const robot::JointVector& limit = robot::lbr_med7_limits().position_rad;
  return 1.0 - q.cwiseQuotient(limit).cwiseAbs().maxCoeff();
}

double configuration_quality(const robot::JointVector& q, const robot::Pose& tool) {
  return std::min(min_singular_value(q, tool) / 0.1, joint_limit_distance(q) / 0.5);
}

robot::JointVector optimise_self_motion(const robot::JointVector& q_start, const robot::Pose& tool,
                                        int iterations) {
  robot::JointVector q = q_start;
  const robot::Pose target = robot::tool_pose(q_start, tool);
  constexpr double kFdStep = 1e-6;
  for (int iteration = 0; iteration < iterations; ++iteration) {
    robot::JointVector gradient;
    const double c0 = surrogate_criterion(q, tool);
    for (int i = 0; i < kJoints; ++i) {
      robot::JointVector qi = q;
      qi(i) += kFdStep;
      gradient(i) = (surrogate_criterion(qi, tool) - c0) / kFdStep;
    }
    const robot::Jacobian j = robot::geometric_jacobian(q, tool);
    const Eigen::Matrix<double, 7, 6> j_pinv =
        j.transpose() * (j * j.transpose()).ldlt().solve(Matrix6::Identity());
    const robot::JointVector ascent = (robot::JointMatrix::Identity() - j_pinv * j) * gradient;
    // Backtracking: accept the largest step (<= 0.05 rad) that improves c after re-projection.
    double alpha = 0.05 / std::max(ascent.cwiseAbs().maxCoeff(), 1e-12);
    bool improved = false;
    for (int trial = 0; trial < 8 && !improved; ++trial, alpha *= 0.5) {
      const IkResult projected = solve_pose_ik(target, q + alpha * ascent, tool, 50);
      if (projected.converged && surrogate_criterion(projected.q_rad, tool) > c0) {
        q = projected.q_rad;
        improved = true;
      }
    }
    if (!improved) break;
  }
  return q;
}

}  // namespace needle::path
