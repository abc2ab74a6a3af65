#include "firmware/mpc/dense_factorisation.hpp"

#include <cmath>

namespace needle::mpc::detail {
namespace {
constexpr int kN = kHorizon;
}  // namespace

bool cholesky_solve(DenseBlock& m, int n, double (&rhs)[kN]) {
  for (int j = 0; j < n; ++j) {
    double d = m[j][j];
    for (int k = 0; k < j; ++k) d -= m[j][k] * m[j][k];
    if (!(d > 0.0)) return false;
    d = std::sqrt(d);
    m[j][j] = d;
    // Four rows at a time share the loads of row j (each dot product keeps its own order of
    // summation, so the result is the same as one row at a time).
    const double* row_j = m[j];
    int i = j + 1;
    for (; i + 3 < n; i += 4) {
      const double *r0 = m[i], *r1 = m[i + 1], *r2 = m[i + 2], *r3 = m[i + 3];
      double s0 = r0[j], s1 = r1[j], s2 = r2[j], s3 = r3[j];
      for (int k = 0; k < j; ++k) {
        const double v = row_j[k];
        s0 -= r0[k] * v;
        s1 -= r1[k] * v;
        s2 -= r2[k] * v;
        s3 -= r3[k] * v;
      }
      m[i][j] = s0 / d;
      m[i + 1][j] = s1 / d;
      m[i + 2][j] = s2 / d;
      m[i + 3][j] = s3 / d;
    }
    for (; i < n; ++i) {
      double s = m[i][j];
      for (int k = 0; k < j; ++k) s -= m[i][k] * row_j[k];
      m[i][j] = s / d;
    }
  }
  for (int i = 0; i < n; ++i) {
    double s = rhs[i];
    for (int k = 0; k < i; ++k) s -= m[i][k] * rhs[k];
    rhs[i] = s / m[i][i];
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = rhs[i];
    for (int k = i + 1; k < n; ++k) s -= m[k][i] * rhs[k];
    rhs[i] = s / m[i][i];
  }
  return true;
}

bool householder_qr(DenseBlock& at, int n, int m, DenseBlock& reflector, DenseBlock& r_factor) {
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

void apply_reflectors_transposed(const DenseBlock& reflector, int n, int m, double* x) {
  for (int j = 0; j < m; ++j) {
    double dot = 0.0;
    for (int r = j; r < n; ++r) dot += reflector[j][r] * x[r];
    for (int r = j; r < n; ++r) x[r] -= 2.0 * dot * reflector[j][r];
  }
}

void apply_reflectors(const DenseBlock& reflector, int n, int m, double* x) {
  for (int j = m - 1; j >= 0; --j) {
    double dot = 0.0;
    for (int r = j; r < n; ++r) dot += reflector[j][r] * x[r];
    for (int r = j; r < n; ++r) x[r] -= 2.0 * dot * reflector[j][r];
  }
}

}  // namespace needle::mpc::detail
