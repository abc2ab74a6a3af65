// The quasi-periodic kernel against its closed form and its derivative against central
// differences; hyperparameter validation; the packed sliding factor against Eigen's LLT.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "firmware/gp/quasi_periodic_kernel.hpp"
#include "firmware/gp/sliding_cholesky.hpp"

namespace needle::gp {
namespace {

constexpr double kPi = 3.14159265358979323846;
const QuasiPeriodicHyperparameters kH{25.0, 20.0, 1.0, 4.0, 0.01};

TEST(QuasiPeriodicKernel, MatchesTheScikitLearnClosedForm) {
  const QuasiPeriodicKernel k(kH);
  for (double tau : {0.0, 0.013, -0.4, 1.0, 2.0, 3.7, -6.2, 12.0}) {
    const double expected = 25.0 * std::exp(-tau * tau / (2.0 * 400.0)) *
                            std::exp(-2.0 * std::pow(std::sin(kPi * std::abs(tau) / 4.0), 2) / 1.0);
    EXPECT_NEAR(k.value(tau), expected, 1e-14 * 25.0) << tau;
    EXPECT_DOUBLE_EQ(k.value(tau), k.value(-tau));
  }
  EXPECT_DOUBLE_EQ(k.value(0.0), k.prior_variance());
  // One full period apart the periodic factor is 1 again: only the envelope remains.
  EXPECT_NEAR(k.value(4.0), 25.0 * std::exp(-16.0 / 800.0), 1e-12);
}

TEST(QuasiPeriodicKernel, DerivativeMatchesCentralDifferences) {
  const QuasiPeriodicKernel k({30.0, 1.7, 0.6, 3.3, 0.02});
  const double h = 1e-6;
  for (double tau = -7.0; tau <= 7.0; tau += 0.37) {
    const double central = (k.value(tau + h) - k.value(tau - h)) / (2.0 * h);
    EXPECT_NEAR(k.derivative(tau), central, 1e-7 * (1.0 + std::abs(central))) << tau;
  }
}

TEST(QuasiPeriodicKernel, ValidationRejectsBadHyperparameters) {
  EXPECT_EQ(validate(kH), HyperparameterError::kNone);
  QuasiPeriodicHyperparameters h = kH;
  h.period_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(validate(h), HyperparameterError::kNotFinite);
  h = kH;
  h.signal_variance = 0.0;
  EXPECT_EQ(validate(h), HyperparameterError::kSignalVarianceOutOfRange);
  h = kH;
  h.length_scale_s = -1.0;
  EXPECT_EQ(validate(h), HyperparameterError::kLengthScaleOutOfRange);
  h = kH;
  h.periodic_length_scale = 1e-4;
  EXPECT_EQ(validate(h), HyperparameterError::kPeriodicLengthScaleOutOfRange);
  h = kH;
  h.period_s = 0.0;
  EXPECT_EQ(validate(h), HyperparameterError::kPeriodOutOfRange);
  h = kH;
  h.noise_variance = 1e-9 * h.signal_variance;  // too ill-conditioned
  EXPECT_EQ(validate(h), HyperparameterError::kNoiseVarianceOutOfRange);
  EXPECT_STRNE(describe(HyperparameterError::kNoiseVarianceOutOfRange), "ok");
}

// Random SPD matrix of a window with irregular time stamps.
Eigen::MatrixXd window_matrix(const Eigen::VectorXd& t, const QuasiPeriodicKernel& k) {
  const Eigen::Index n = t.size();
  Eigen::MatrixXd m(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j)
      m(i, j) = k.value(t(i) - t(j)) + (i == j ? k.noise_variance() : 0.0);
  return m;
}

double max_factor_difference(const SlidingCholesky& f, const Eigen::MatrixXd& l) {
  double d = 0.0;
  for (int i = 0; i < f.size(); ++i)
    for (int j = 0; j <= i; ++j) d = std::max(d, std::abs(f.at(i, j) - l(i, j)));
  return d;
}

TEST(SlidingCholesky, AppendDropAndPopAgreeWithEigenLlt) {
  const QuasiPeriodicKernel k(kH);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> step(0.01, 0.08);
  Eigen::VectorXd t(60);
  t(0) = 0.0;
  for (Eigen::Index i = 1; i < t.size(); ++i) t(i) = t(i - 1) + step(rng);

  auto f = std::make_unique<SlidingCholesky>();
  Eigen::VectorXd row(t.size());
  int first = 0;  // index in t of the window's oldest sample
  for (int next = 0; next < t.size(); ++next) {
    const int n = f->size();
    for (int i = 0; i < n; ++i) row(i) = k.value(t(next) - t(first + i));
    f->forward_solve(row.data(), row.data());
    const double d2 = k.prior_variance() + k.noise_variance() - row.head(n).squaredNorm();
    ASSERT_TRUE(f->append_row(row.data(), std::sqrt(d2)));
    if (f->size() > 25) {
      f->drop_oldest();
      ++first;
    }
    const Eigen::MatrixXd l = window_matrix(t.segment(first, f->size()), k).llt().matrixL();
    ASSERT_LE(max_factor_difference(*f, l), 1e-12) << "after sample " << next;
  }
  // Popping the newest leaves the factor of the shorter window.
  f->pop_newest();
  const Eigen::MatrixXd l = window_matrix(t.segment(first, f->size()), k).llt().matrixL();
  EXPECT_LE(max_factor_difference(*f, l), 1e-12);

  // Solves against the dense factor.
  const int n = f->size();
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0);
  Eigen::VectorXd x = b;
  f->forward_solve(x.data(), x.data());
  EXPECT_LE((l.triangularView<Eigen::Lower>() * x - b).norm(), 1e-12 * b.norm());
  Eigen::VectorXd y = b;
  f->backward_solve(y.data());
  EXPECT_LE((l.transpose().triangularView<Eigen::Upper>() * y - b).norm(), 1e-12 * b.norm());
  EXPECT_NEAR(f->half_log_determinant(), l.diagonal().array().log().sum(), 1e-12);
  EXPECT_FALSE(f->append_row(b.data(), -1.0)) << "non-positive diagonal must be refused";
  EXPECT_FALSE(f->append_row(b.data(), std::numeric_limits<double>::quiet_NaN()));
}

}  // namespace
}  // namespace needle::gp
