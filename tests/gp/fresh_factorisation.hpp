#pragma once
// A window's sliding factor and solution against a fresh Cholesky factorisation of the same
// window's matrix (Eigen's LLT of the kernel matrix built from the stored bins).
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "firmware/gp/sliding_window_gp.hpp"

namespace needle::gp {

struct FactorError {
  double factor = 0.0;  // max |L - L_fresh| / max |L_fresh|
  double alpha = 0.0;   // same for K^-1 (y - m), via the posterior mean at the newest sample
};

inline FactorError compare_with_fresh_factorisation(const SlidingWindowGp& gp) {
  const int n = gp.size();
  const QuasiPeriodicKernel& k = gp.kernel();
  Eigen::MatrixXd matrix(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      matrix(i, j) = k.value(gp.time_s(i) - gp.time_s(j)) + (i == j ? gp.noise_variance(i) : 0.0);
  const Eigen::LLT<Eigen::MatrixXd> fresh(matrix);
  const Eigen::MatrixXd l_fresh = fresh.matrixL();
  double max_diff = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j <= i; ++j)
      max_diff = std::max(max_diff, std::abs(gp.factor().at(i, j) - l_fresh(i, j)));
  FactorError error;
  error.factor = max_diff / l_fresh.cwiseAbs().maxCoeff();

  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) y(i) = gp.value(i) - gp.window_mean();
  const Eigen::VectorXd alpha = fresh.solve(y);
  Eigen::VectorXd k_star(n);
  const double t_star = gp.time_s(n - 1) + 0.1;
  for (int i = 0; i < n; ++i) k_star(i) = k.value(t_star - gp.time_s(i));
  const double mean_fresh = gp.window_mean() + k_star.dot(alpha);
  AxisPrediction p;
  gp.predict(t_star, 0.005, 1, 0, p);
  error.alpha = std::abs(p.mean(0) - mean_fresh) / (std::abs(mean_fresh) + y.cwiseAbs().maxCoeff());
  return error;
}

}  // namespace needle::gp
