#include "firmware/clik/damped_least_squares.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

namespace needle::clik {

DampedSolution solve_damped_least_squares(const robot::Jacobian& jacobian, const CartesianVector& r,
                                          const robot::JointVector& z,
                                          double singular_value_threshold, double max_damping,
                                          SingularValue mode, int nonzero_columns) {
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  const Matrix6 jjt = jacobian * jacobian.transpose();
  const double threshold2 = singular_value_threshold * singular_value_threshold;
  const CartesianVector residual = r - jacobian * z;
  DampedSolution solution;

  const bool rank_deficient = nonzero_columns < kCartesianDof;  // sigma_min = 0 exactly

  bool regular = false;
  if (mode == SingularValue::kWhenDamped && !rank_deficient) {
    const Eigen::LLT<Matrix6> shifted(jjt - threshold2 * Matrix6::Identity());
    regular = shifted.info() == Eigen::Success;
  }
  double lambda2 = 0.0;
  if (regular) {
    solution.min_singular_value = singular_value_threshold;
    solution.singular_value_exact = false;
  } else if (rank_deficient) {
    solution.min_singular_value = 0.0;
    solution.singular_value_exact = true;
    lambda2 = max_damping * max_damping;
  } else {
    // Eigenvalues of J J^T are the squared singular values of J (ascending order).
    const Eigen::SelfAdjointEigenSolver<Matrix6> eigen(jjt, Eigen::EigenvaluesOnly);
    const double sigma2_min = eigen.eigenvalues()(0) > 0.0 ? eigen.eigenvalues()(0) : 0.0;
    solution.min_singular_value = std::sqrt(sigma2_min);
    solution.singular_value_exact = true;
    if (sigma2_min < threshold2)
      lambda2 = max_damping * max_damping * (1.0 - sigma2_min / threshold2);
  }
  solution.damping = std::sqrt(lambda2);

  const Eigen::LLT<Matrix6> factor(jjt + lambda2 * Matrix6::Identity());
  const CartesianVector y = factor.solve(residual);
  solution.qd_rad_s = z + jacobian.transpose() * y;
  solution.task_multiplier = y;
  solution.shortfall = lambda2 * y;  // r - J qd = residual - J J^T y = lambda^2 y
  return solution;
}

}  // namespace needle::clik
