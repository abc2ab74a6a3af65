#include "codegen/gp/window_likelihood.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

namespace needle::codegen {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

LogHyperparameters to_log(const gp::QuasiPeriodicHyperparameters& h) {
  LogHyperparameters x;
  x << std::log(h.signal_variance), std::log(h.length_scale_s), std::log(h.periodic_length_scale),
      std::log(h.period_s), std::log(h.noise_variance);
  return x;
}

gp::QuasiPeriodicHyperparameters from_log(const LogHyperparameters& x) {
  return {std::exp(x(0)), std::exp(x(1)), std::exp(x(2)), std::exp(x(3)), std::exp(x(4))};
}

double window_log_likelihood(const Eigen::VectorXd& t_s, const Eigen::VectorXd& y_centred,
                             const gp::QuasiPeriodicHyperparameters& h,
                             LogHyperparameters* gradient) {
  const Eigen::Index n = t_s.size();
  const double c = h.signal_variance;
  const double l2 = h.length_scale_s * h.length_scale_s;
  const double lp2 = h.periodic_length_scale * h.periodic_length_scale;
  const double p = h.period_s;
  Eigen::MatrixXd kf(n, n);
  Eigen::MatrixXd tau(n, n);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < n; ++i) {
      const double d = t_s(i) - t_s(j);
      const double s = std::sin(kPi * d / p);
      tau(i, j) = d;
      kf(i, j) = c * std::exp(-d * d / (2.0 * l2) - 2.0 * s * s / lp2);
    }
  Eigen::MatrixXd k = kf;
  k.diagonal().array() += h.noise_variance;
  const Eigen::LLT<Eigen::MatrixXd> llt(k);
  if (llt.info() != Eigen::Success) return -std::numeric_limits<double>::infinity();
  const Eigen::VectorXd alpha = llt.solve(y_centred);
  const double half_log_det = llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
  const double lml = -0.5 * y_centred.dot(alpha) - half_log_det -
                     0.5 * static_cast<double>(n) * std::log(2.0 * kPi);
  if (gradient != nullptr) {
    // W = alpha alpha' - K^-1; each gradient entry is 1/2 sum_ij W_ij dK_ij.
    Eigen::MatrixXd w = -llt.solve(Eigen::MatrixXd::Identity(n, n));
    w += alpha * alpha.transpose();
    double g_c = 0.0, g_l = 0.0, g_lp = 0.0, g_p = 0.0;
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index i = 0; i < n; ++i) {
        const double wk = w(i, j) * kf(i, j);
        const double d = tau(i, j);
        const double s = std::sin(kPi * d / p);
        g_c += wk;
        g_l += wk * d * d / l2;
        g_lp += wk * 4.0 * s * s / lp2;
        g_p += wk * (2.0 * kPi * d / (p * lp2)) * std::sin(2.0 * kPi * d / p);
      }
    *gradient << 0.5 * g_c, 0.5 * g_l, 0.5 * g_lp, 0.5 * g_p, 0.5 * h.noise_variance * w.trace();
  }
  return lml;
}

}  // namespace needle::codegen
