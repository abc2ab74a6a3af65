#pragma once
// Dense factorisations of the joint QP solver on fixed kHorizon x kHorizon arrays (leading blocks
// used): no heap, no Eigen decompositions, loops over contiguous rows. Included only from
// firmware/mpc.
#include <algorithm>
#include <cmath>

#include "firmware/mpc/joint_qp.hpp"

namespace needle::mpc::detail {

// Square work array of the solver: the leading n x n block is used.
using DenseBlock = double[kHorizon][kHorizon];

// In-place Cholesky of the leading n x n block (lower triangle) and solve; false if not SPD.
bool cholesky_solve(DenseBlock& m, int n, double (&rhs)[kHorizon]);

// Householder reflectors of householder_qr: reflector j (unit 2-norm) in row j of v, non-zero in
// entries j..end[j]-1 only.
struct Reflectors {
  DenseBlock v;
  int end[kHorizon];
};

// Inline (unlike cholesky_solve): the exact solve (active_set_polish.cpp) calls them on its local
// arrays, and inlined there the compiler knows that they do not alias.
// Householder QR of the n x m matrix A (n >= m), stored transposed (column c of A in row c of
// `at`, so every loop runs over contiguous memory), R in r_factor. Column c of A is non-zero in
// entries 0..column_end[c]-1 only, column_end non-decreasing (the MPC's active rows in stage
// order: a row depends on the inputs up to its stage), so reflector j only spans entries
// j..column_end[j]-1 and leaves the later columns inside their supports: the loops skip exact
// zeros (the same result as over all n entries). False if a column is (numerically) dependent.
inline bool householder_qr(DenseBlock& at, int n, int m, const int (&column_end)[kHorizon],
                           Reflectors& reflector, DenseBlock& r_factor) {
  double first_norm = 0.0;
  int end = 0;
  for (int j = 0; j < m; ++j) {
    // Kept non-decreasing: a reflector's fill-in must stay inside the later columns' supports.
    end = std::max(end, std::min(column_end[j], n));
    reflector.end[j] = end;
    const double* column = at[j];
    double norm2 = 0.0;
    for (int r = j; r < end; ++r) norm2 += column[r] * column[r];
    const double norm = std::sqrt(norm2);
    if (j == 0) first_norm = norm;
    if (!(norm > 1e-13 * first_norm) || !(norm > 0.0)) return false;
    const double alpha = column[j] > 0.0 ? -norm : norm;
    double* v = reflector.v[j];
    double v_norm2 = 0.0;
    for (int r = j; r < end; ++r) {
      v[r] = column[r] - (r == j ? alpha : 0.0);
      v_norm2 += v[r] * v[r];
    }
    for (int r = end; r < n; ++r) v[r] = 0.0;
    const double scale = 1.0 / std::sqrt(v_norm2);
    for (int r = j; r < end; ++r) v[r] *= scale;
    for (int c = j + 1; c < m; ++c) {
      double* other = at[c];
      double dot = 0.0;
      for (int r = j; r < end; ++r) dot += v[r] * other[r];
      for (int r = j; r < end; ++r) other[r] -= 2.0 * dot * v[r];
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

// x <- Q' x and x <- Q x for the m reflectors of householder_qr (Q = P_0 P_1 ... P_{m-1}).
inline void apply_reflectors_transposed(const Reflectors& reflector, int m, double* x) {
  for (int j = 0; j < m; ++j) {
    const double* v = reflector.v[j];
    double dot = 0.0;
    for (int r = j; r < reflector.end[j]; ++r) dot += v[r] * x[r];
    for (int r = j; r < reflector.end[j]; ++r) x[r] -= 2.0 * dot * v[r];
  }
}

inline void apply_reflectors(const Reflectors& reflector, int m, double* x) {
  for (int j = m - 1; j >= 0; --j) {
    const double* v = reflector.v[j];
    double dot = 0.0;
    for (int r = j; r < reflector.end[j]; ++r) dot += v[r] * x[r];
    for (int r = j; r < reflector.end[j]; ++r) x[r] -= 2.0 * dot * v[r];
  }
}

}  // namespace needle::mpc::detail
