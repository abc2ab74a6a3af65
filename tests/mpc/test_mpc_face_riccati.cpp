// The projected Newton method's face step by the Riccati recursion (firmware/mpc/face_riccati.hpp)
// against the dense face system built independently: H and the rows s_i from the state-space
// model step by step (tests/mpc/dense_qp_reference.hpp, the oracle's weights and limits), the
// penalty terms rho_i s_i s_i' added explicitly and (H + ...)_FF d_F = -g_F solved by Eigen's LLT.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "firmware/mpc/face_riccati.hpp"
#include "tests/mpc/dense_qp_reference.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"
#include "tests/mpc/oracle_joint_limits.hpp"

namespace needle::mpc::test {
namespace {

constexpr int kN = kHorizon;

struct FaceCase {
  detail::RowPenalties penalties{};
  bool fixed[kN] = {};
  HorizonInputs gradient = HorizonInputs::Zero();
};

// The face Hessian H + sum_i rho_i s_i s_i' (all inputs).
Eigen::MatrixXd face_hessian(const DenseQp& qp, const FaceCase& c) {
  // Rows of G: u upper / lower, then per stage q upper, q lower, qd upper, qd lower, then each
  // braking row upper, lower: the upper rows are the s_i.
  Eigen::MatrixXd m = qp.hessian;
  for (int k = 0; k < kN; ++k) {
    const Eigen::VectorXd sq = qp.constraint_matrix.row(2 * kN + 4 * k).transpose();
    const Eigen::VectorXd sv = qp.constraint_matrix.row(2 * kN + 4 * k + 2).transpose();
    m += c.penalties.q[k] * sq * sq.transpose() + c.penalties.qd[k] * sv * sv.transpose();
  }
  for (int e = 0; e < kBrakingRows; ++e) {
    const Eigen::VectorXd sb = qp.constraint_matrix.row(6 * kN + 2 * e).transpose();
    m += c.penalties.braking[e] * sb * sb.transpose();
  }
  return m;
}

// Normwise backward error of d on the face system: |M_FF d_F + g_F| / (|M_FF| |d_F| + |g_F|).
double backward_error(const Eigen::MatrixXd& m, const FaceCase& c, const Eigen::VectorXd& d) {
  double residual = 0.0, m_norm = 0.0, d_norm = 0.0, g_norm = 0.0;
  for (int r = 0; r < kN; ++r) {
    if (c.fixed[r]) continue;
    double t = c.gradient(r), row = 0.0;
    for (int col = 0; col < kN; ++col) {
      if (c.fixed[col]) continue;
      t += m(r, col) * d(col);
      row += std::fabs(m(r, col));
    }
    residual = std::fmax(residual, std::fabs(t));
    m_norm = std::fmax(m_norm, row);
    d_norm = std::fmax(d_norm, std::fabs(d(r)));
    g_norm = std::fmax(g_norm, std::fabs(c.gradient(r)));
  }
  return residual / std::fmax(m_norm * d_norm + g_norm, 1e-300);
}

// Dense reference: d_F from the LLT of the face Hessian m, d = 0 on the fixed inputs.
Eigen::VectorXd dense_direction(const Eigen::MatrixXd& m, const FaceCase& c) {
  std::vector<int> free_index;
  for (int k = 0; k < kN; ++k)
    if (!c.fixed[k]) free_index.push_back(k);
  const int n = static_cast<int>(free_index.size());
  Eigen::MatrixXd m_ff(n, n);
  Eigen::VectorXd rhs(n);
  for (int r = 0; r < n; ++r) {
    rhs(r) = -c.gradient(free_index[r]);
    for (int col = 0; col < n; ++col) m_ff(r, col) = m(free_index[r], free_index[col]);
  }
  const Eigen::VectorXd d_free = m_ff.llt().solve(rhs);
  Eigen::VectorXd d = Eigen::VectorXd::Zero(kN);
  for (int r = 0; r < n; ++r) d(free_index[r]) = d_free(r);
  return d;
}

DenseQp oracle_qp(int joint) {
  const Eigen::VectorXd zero_points = Eigen::VectorXd::Zero(kN + 1);
  return build_dense_qp(TrackingWeights{}, 0.0, 0.0, zero_points, zero_points,
                        Eigen::VectorXd::Zero(kN), oracle_joint_limits(oracle(), joint));
}

// Penalties as the augmented Lagrangian has them: a row penalised with probability `share`, its
// rho spanning the generated initial penalties times the outer loop's growth (up to 1e6).
FaceCase random_case(std::mt19937_64& rng, double share, double fixed_share) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto rho = [&]() { return unit(rng) < share ? std::pow(10.0, -2.0 + 12.0 * unit(rng)) : 0.0; };
  FaceCase c;
  for (int k = 0; k < kN; ++k) {
    c.penalties.q[k] = rho();
    c.penalties.qd[k] = rho();
    c.fixed[k] = unit(rng) < fixed_share;
    c.gradient(k) = std::pow(10.0, -3.0 + 6.0 * unit(rng)) * (unit(rng) < 0.5 ? -1.0 : 1.0);
  }
  for (int e = 0; e < kBrakingRows; ++e) c.penalties.braking[e] = rho();
  return c;
}

TEST(MpcFaceRiccati, WithoutPenaltiesItIsTheGeneratedInverseHessian) {
  // No fixed input, no penalty: d = -H^-1 g with the generated H^-1 (codegen's LDLT).
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const detail::RowPenalties none{};
    const bool fixed[kN] = {};
    HorizonInputs g;
    for (int k = 0; k < kN; ++k) g(k) = normal(rng);
    HorizonInputs d;
    ASSERT_TRUE(detail::face_newton_direction(none, fixed, g, d));
    const Eigen::Map<const Eigen::Matrix<double, kN, kN, Eigen::RowMajor>> h_inv(
        generated::kHessianInverse);
    const HorizonInputs expected = -(h_inv * g);
    EXPECT_LE((d - expected).lpNorm<Eigen::Infinity>(), 1e-10 * expected.lpNorm<Eigen::Infinity>());
  }
}

// Penalties up to 1e10 make the face Hessian ill-conditioned (the dense solution itself then
// differs from the exact one in its leading digits), so the test is the backward error of the
// Riccati direction on the dense system, next to the dense LLT's own; the forward difference is
// gated where the penalties stay moderate.
TEST(MpcFaceRiccati, SolvesTheDenseFaceSystem) {
  std::mt19937_64 rng(11);
  double worst_backward = 0.0, worst_dense_backward = 0.0, worst_moderate = 0.0;
  int cases = 0;
  for (int joint = 0; joint < kJoints; ++joint) {
    const DenseQp qp = oracle_qp(joint);
    for (double share : {0.0, 0.1, 0.5, 1.0}) {
      for (double fixed_share : {0.0, 0.3, 0.8, 1.0}) {
        for (int trial = 0; trial < 10; ++trial) {
          const FaceCase c = random_case(rng, share, fixed_share);
          HorizonInputs d;
          ASSERT_TRUE(detail::face_newton_direction(c.penalties, c.fixed, c.gradient, d));
          for (int k = 0; k < kN; ++k) {
            if (c.fixed[k]) {
              ASSERT_EQ(d(k), 0.0) << "a fixed input moved";
            }
          }
          const Eigen::MatrixXd m = face_hessian(qp, c);
          const Eigen::VectorXd expected = dense_direction(m, c);
          const double backward = backward_error(m, c, d);
          worst_backward = std::fmax(worst_backward, backward);
          worst_dense_backward = std::fmax(worst_dense_backward, backward_error(m, c, expected));
          EXPECT_LE(backward, 1e-14) << "joint " << joint << " share " << share << " fixed "
                                     << fixed_share << " trial " << trial;
          double largest_rho = 0.0;
          for (int k = 0; k < kN; ++k)
            largest_rho = std::fmax(largest_rho, std::fmax(c.penalties.q[k], c.penalties.qd[k]));
          for (int e = 0; e < kBrakingRows; ++e)
            largest_rho = std::fmax(largest_rho, c.penalties.braking[e]);
          if (largest_rho <= 1e6) {
            const double scale = std::fmax(expected.lpNorm<Eigen::Infinity>(), 1e-300);
            const double error = (d - expected).lpNorm<Eigen::Infinity>() / scale;
            worst_moderate = std::fmax(worst_moderate, error);
            EXPECT_LE(error, 1e-9) << "joint " << joint << " trial " << trial;
          }
          ++cases;
        }
      }
    }
  }
  std::printf(
      "face Riccati: %d cases, backward error worst %.2e (dense LLT %.2e), forward difference "
      "to the LLT with rho <= 1e6 worst %.2e\n",
      cases, worst_backward, worst_dense_backward, worst_moderate);
}

TEST(MpcFaceRiccati, RejectsANonFinitePenalty) {
  detail::RowPenalties penalties{};
  penalties.q[kN - 1] = NAN;
  const bool fixed[kN] = {};
  HorizonInputs d;
  EXPECT_FALSE(detail::face_newton_direction(penalties, fixed, HorizonInputs::Ones(), d));
}

}  // namespace
}  // namespace needle::mpc::test
