// The exact solve's Householder QR (firmware/mpc/dense_factorisation.hpp) on matrices shaped like
// the MPC's active rows: column c non-zero in its first column_end[c] entries only, column_end
// non-decreasing. Keeping each reflector inside those supports must give the same R, the same
// reflectors and the same Q x and Q'x, to the bit, as reflectors over all n entries, and the
// factorisation must reproduce A.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <random>

#include "firmware/mpc/dense_factorisation.hpp"

namespace needle::mpc::detail {
namespace {

struct StaircaseCase {
  DenseBlock at{};  // column c of A in row c
  int column_end[kHorizon] = {};
  int n = 0, m = 0;
};

StaircaseCase random_staircase(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> size(1, kHorizon);
  std::normal_distribution<double> normal(0.0, 1.0);
  StaircaseCase c;
  c.n = size(rng);
  c.m = std::uniform_int_distribution<int>(1, c.n)(rng);
  // Supports end at or after the column's own index (independent columns), non-decreasing.
  int end = 0;
  for (int col = 0; col < c.m; ++col) {
    end = std::max(end, col + 1);
    end = std::min(c.n, end + std::uniform_int_distribution<int>(0, 2)(rng));
    c.column_end[col] = end;
    for (int r = 0; r < end; ++r) c.at[col][r] = normal(rng);
  }
  return c;
}

TEST(MpcDenseFactorisation, QrInsideTheSupportsIsTheFullQrToTheBit) {
  std::mt19937_64 rng(17);
  int factored = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    StaircaseCase c = random_staircase(rng);
    DenseBlock at_full, at_support;
    std::copy(&c.at[0][0], &c.at[0][0] + kHorizon * kHorizon, &at_full[0][0]);
    std::copy(&c.at[0][0], &c.at[0][0] + kHorizon * kHorizon, &at_support[0][0]);
    int all_rows[kHorizon];
    std::fill(all_rows, all_rows + kHorizon, c.n);
    Reflectors q_full, q_support;
    DenseBlock r_full{}, r_support{};
    const bool ok_full = householder_qr(at_full, c.n, c.m, all_rows, q_full, r_full);
    const bool ok_support =
        householder_qr(at_support, c.n, c.m, c.column_end, q_support, r_support);
    ASSERT_EQ(ok_full, ok_support) << "trial " << trial;
    if (!ok_full) continue;
    ++factored;
    for (int j = 0; j < c.m; ++j) {
      for (int k = j; k < c.m; ++k) ASSERT_EQ(r_full[j][k], r_support[j][k]) << trial;
      for (int r = 0; r < c.n; ++r) ASSERT_EQ(q_full.v[j][r], q_support.v[j][r]) << trial;
    }
    double x_full[kHorizon], x_support[kHorizon];
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int r = 0; r < c.n; ++r) x_full[r] = x_support[r] = normal(rng);
    apply_reflectors(q_full, c.m, x_full);
    apply_reflectors(q_support, c.m, x_support);
    for (int r = 0; r < c.n; ++r) ASSERT_EQ(x_full[r], x_support[r]) << trial;
    apply_reflectors_transposed(q_full, c.m, x_full);
    apply_reflectors_transposed(q_support, c.m, x_support);
    for (int r = 0; r < c.n; ++r) ASSERT_EQ(x_full[r], x_support[r]) << trial;
    // Q [R; 0] reproduces A, column by column.
    for (int col = 0; col < c.m; ++col) {
      double a[kHorizon] = {};
      for (int j = 0; j <= col; ++j) a[j] = r_support[j][col];
      apply_reflectors(q_support, c.m, a);
      for (int r = 0; r < c.n; ++r) ASSERT_NEAR(a[r], c.at[col][r], 1e-12) << trial;
    }
  }
  EXPECT_GT(factored, 1900);
}

TEST(MpcDenseFactorisation, MoreColumnsThanEntriesInTheirSupportsAreDependent) {
  // Two active rows that depend on the first free input only (two rows of one stage with one free
  // input before it): both variants report dependent columns.
  for (int end : {1, 2}) {
    DenseBlock at{};
    at[0][0] = 1.0;
    at[1][0] = 3.0;
    const int column_end[kHorizon] = {end, end};
    Reflectors q;
    DenseBlock r{};
    EXPECT_FALSE(householder_qr(at, 2, 2, column_end, q, r)) << end;
  }
}

}  // namespace
}  // namespace needle::mpc::detail
