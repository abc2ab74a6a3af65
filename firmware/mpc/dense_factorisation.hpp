#pragma once
// Dense factorisations of the joint QP solver on fixed kHorizon x kHorizon arrays (leading blocks
// used): no heap, no Eigen decompositions, loops over contiguous rows. Included only from
// firmware/mpc.
#include <cmath>

#include "firmware/mpc/joint_qp.hpp"

namespace needle::mpc::detail {

// Square work array of the solver: the leading n x n block is used.
using DenseBlock = double[kHorizon][kHorizon];

// In-place Cholesky of the leading n x n block (lower triangle) and solve; false if not SPD.
bool cholesky_solve(DenseBlock& m, int n, double (&rhs)[kHorizon]);

// Inline (unlike cholesky_solve): the exact solve (active_set_polish.cpp) calls them on its local
// arrays, and inlined there the compiler knows that they do not alias.
// Householder QR of the n x m matrix A (n >= m), stored transposed (column c of A in row c of
// `at`, so every loop runs over contiguous memory): reflector j (unit 2-norm, entries j..n-1) in
// row j of `reflector`, R in r_factor. False if a column is (numerically) dependent.
inline bool householder_qr(DenseBlock& at, int n, int m, DenseBlock& reflector,
                           DenseBlock& r_factor) {
  double first_norm = 0.0;
  for (int j = 0; j < m; ++j) {
    const double* column = at[j];
    double norm2 = 0.0;
    for (int r = j; r < n; ++r) norm2 += column[r] * column[r];
    const double norm = std::sqrt(norm2);
    if (j == 0) first_norm = norm;
    if (!(norm > 1e-13 * first_norm) || !(norm > 0.0)) return false;
    const double alpha = column[j] > 0.0 ? -norm : norm;
    double* v = reflector[j];
    double v_norm2 = 0.0;
    for (int r = j; r < n; ++r) {
      v[r] = column[r] - (r == j ? alpha : 0.0);
      v_norm2 += v[r] * v[r];
    }
    const double scale = 1.0 / std::sqrt(v_norm2);
    for (int r = j; r < n; ++r) v[r] *= scale;
    for (int c = j + 1; c < m; ++c) {
      double* other = at[c];
      double dot = 0.0;
      for (int r = j; r < n; ++r) dot += v[r] * other[r];
      for (int r = j; r < n; ++r) other[r] -= 2.0 * dot * v[r];
      r_factor[j][c] = other[j];
    }
    r_factor[j][j] = alpha;
  }
  // A column whose norm collapsed relative to the largest diagonal of R is dependent too.
  double r_max = 0.0, r_min = INFINITY;
  for (int j = 0; j < m; ++j) {
    r_max = std::fmax(r_max, std::fabs(r_factor[j][j]));
    r_min = std::fmin(r_min, std::fabs(r_factor[j][j]));
  }
  return r_min > 1e-13 * r_max;
}

// x <- Q' x and x <- Q x for the reflectors of householder_qr (Q = P_0 P_1 ... P_{m-1}).
inline void apply_reflectors_transposed(const DenseBlock& reflector, int n, int m, double* x) {
  for (int j = 0; j < m; ++j) {
    double dot = 0.0;
    for (int r = j; r < n; ++r) dot += reflector[j][r] * x[r];
    for (int r = j; r < n; ++r) x[r] -= 2.0 * dot * reflector[j][r];
  }
}

inline void apply_reflectors(const DenseBlock& reflector, int n, int m, double* x) {
  for (int j = m - 1; j >= 0; --j) {
    double dot = 0.0;
    for (int r = j; r < n; ++r) dot += reflector[j][r] * x[r];
    for (int r = j; r < n; ++r) x[r] -= 2.0 * dot * reflector[j][r];
  }
}

}  // namespace needle::mpc::detail
