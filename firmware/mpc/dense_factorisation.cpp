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

}  // namespace needle::mpc::detail
