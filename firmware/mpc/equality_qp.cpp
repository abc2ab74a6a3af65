#include "firmware/mpc/equality_qp.hpp"

namespace needle::mpc::detail {
namespace {
constexpr int kN = kHorizon;

// u_F in Q coordinates starts with y1: R' y1 = target (forward substitution).
void solve_r_transposed(const DenseBlock& r_factor, const double (&target)[kN], int n_rows,
                        double (&v)[kN]) {
  for (int c = 0; c < n_rows; ++c) {
    double t = target[c];
    for (int k = 0; k < c; ++k) t -= r_factor[k][c] * v[k];
    v[c] = t / r_factor[c][c];
  }
}

// Rows 0..n_null-1 of work[] get Z' (one null-space basis vector Z = Q[:, m:] per row), rows
// n_null..2 n_null-1 get (H_FF Z)' (2 n_null < n_free <= N).
void form_null_space_basis(const DenseBlock& h_ff, const DenseBlock& reflector, int n_free,
                           int n_rows, DenseBlock& work) {
  const int n_null = n_free - n_rows;
  for (int b = 0; b < n_null; ++b) {
    double* z = work[b];
    for (int r = 0; r < n_free; ++r) z[r] = 0.0;
    z[n_rows + b] = 1.0;
    apply_reflectors(reflector, n_free, n_rows, z);
    double* hz = work[n_null + b];
    for (int r = 0; r < n_free; ++r) {
      double t = 0.0;
      for (int c = 0; c < n_free; ++c) t += h_ff[r][c] * z[c];
      hz[r] = t;
    }
  }
}

// r - H_FF x for the free inputs x (the residual of stationarity without the rows).
void stationarity_residual(const DenseBlock& h_ff, const double (&rhs)[kN], const double (&x)[kN],
                           int n_free, double (&residual)[kN]) {
  for (int r = 0; r < n_free; ++r) {
    double t = rhs[r];
    for (int c = 0; c < n_free; ++c) t -= h_ff[r][c] * x[c];
    residual[r] = t;
  }
}

// Few free directions (e.g. cruising on the velocity limits): only the null-space basis
// Z = Q[:, m:] is formed, O(n^2 (n - m)), instead of all of Q'H_FF Q, O(m n^2). Same system:
//   Z'H_FF Z y2 = Z'(r - H_FF u_Y),  u_Y = Q (y1, 0);  R lambda = Q1'(r - H_FF u_F).
// `reduced` is storage the caller no longer needs (stack on the M7).
bool solve_by_null_space_basis(const DenseBlock& h_ff, const double (&rhs)[kN],
                               const DenseBlock& reflector, const DenseBlock& r_factor, int n_free,
                               int n_rows, DenseBlock& reduced, double (&v)[kN],
                               double (&u_free)[kN], double (&lambda)[kN]) {
  const int n_null = n_free - n_rows;
  double work[kN][kN];
  form_null_space_basis(h_ff, reflector, n_free, n_rows, work);
  double residual[kN];  // r - H_FF u_Y
  double u_y[kN];
  for (int r = 0; r < n_free; ++r) u_y[r] = r < n_rows ? v[r] : 0.0;
  apply_reflectors(reflector, n_free, n_rows, u_y);
  stationarity_residual(h_ff, rhs, u_y, n_free, residual);
  if (n_null > 0) {
    double y2[kN];
    for (int b = 0; b < n_null; ++b) {
      for (int c = 0; c <= b; ++c) {
        double t = 0.0;
        for (int r = 0; r < n_free; ++r) t += work[b][r] * work[n_null + c][r];
        reduced[b][c] = t;
      }
      double t = 0.0;
      for (int r = 0; r < n_free; ++r) t += work[b][r] * residual[r];
      y2[b] = t;
    }
    if (!cholesky_solve(reduced, n_null, y2)) return false;
    for (int b = 0; b < n_null; ++b) v[n_rows + b] = y2[b];
  }
  for (int r = 0; r < n_free; ++r) u_free[r] = v[r];
  apply_reflectors(reflector, n_free, n_rows, u_free);
  double q_residual[kN];  // Q'(r - H_FF u_F)
  stationarity_residual(h_ff, rhs, u_free, n_free, q_residual);
  apply_reflectors_transposed(reflector, n_free, n_rows, q_residual);
  for (int c = n_rows - 1; c >= 0; --c) {
    double t = q_residual[c];
    for (int k = c + 1; k < n_rows; ++k) t -= r_factor[c][k] * lambda[k];
    lambda[c] = t / r_factor[c][c];
  }
  return true;
}

// Q' H_FF Q, one reflector P = I - 2 v v' at a time as the symmetric rank-2 update
// P M P = M - h w' - w h',  p = M h,  w = 2 p - 2 (h'p) h  (h: reflector j),
// on the lower triangle (rows >= j change, h is zero above j), mirrored at the end.
void reflect_hessian(const DenseBlock& h_ff, const DenseBlock& reflector, int n_free, int n_rows,
                     DenseBlock& qhq) {
  for (int r = 0; r < n_free; ++r)
    for (int c = 0; c <= r; ++c) qhq[r][c] = h_ff[r][c];
  for (int j = 0; j < n_rows; ++j) {
    const double* h = reflector[j];
    // p = M h from the lower triangle, row by row (contiguous): row r >= j gives its part of
    // p_r (columns j..r) and M[r][c] h_r to p_c for c < r.
    double w[kN];
    for (int r = 0; r < n_free; ++r) w[r] = 0.0;
    for (int r = j; r < n_free; ++r) {
      const double hr = h[r];
      double dot = qhq[r][r] * hr;
      for (int c = j; c < r; ++c) dot += qhq[r][c] * h[c];
      for (int c = 0; c < r; ++c) w[c] += qhq[r][c] * hr;
      w[r] += dot;
    }
    double vp = 0.0;
    for (int r = j; r < n_free; ++r) vp += h[r] * w[r];
    for (int r = 0; r < n_free; ++r) w[r] = 2.0 * w[r] - (r >= j ? 2.0 * vp * h[r] : 0.0);
    for (int r = j; r < n_free; ++r) {
      const double vr = h[r], wr = w[r];
      for (int c = 0; c < j; ++c) qhq[r][c] -= vr * w[c];
      for (int c = j; c <= r; ++c) qhq[r][c] -= vr * w[c] + wr * h[c];
    }
  }
  for (int r = 0; r < n_free; ++r)
    for (int c = r + 1; c < n_free; ++c) qhq[r][c] = qhq[c][r];
}

// Many free directions: the whole of Q'H_FF Q is formed (reflect_hessian) and partitioned.
// `reduced` is storage the caller no longer needs (stack on the M7).
bool solve_by_reflected_hessian(const DenseBlock& h_ff, const double (&rhs)[kN],
                                const DenseBlock& reflector, const DenseBlock& r_factor, int n_free,
                                int n_rows, DenseBlock& reduced, double (&v)[kN],
                                double (&u_free)[kN], double (&lambda)[kN]) {
  const int n_null = n_free - n_rows;
  double qhq[kN][kN];
  reflect_hessian(h_ff, reflector, n_free, n_rows, qhq);
  double q_rhs[kN];
  for (int r = 0; r < n_free; ++r) q_rhs[r] = rhs[r];
  apply_reflectors_transposed(reflector, n_free, n_rows, q_rhs);
  if (n_null > 0) {
    double y2[kN];
    for (int r = 0; r < n_null; ++r) {
      for (int c = 0; c <= r; ++c) reduced[r][c] = qhq[n_rows + r][n_rows + c];
      double t = q_rhs[n_rows + r];
      for (int c = 0; c < n_rows; ++c) t -= qhq[n_rows + r][c] * v[c];
      y2[r] = t;
    }
    if (!cholesky_solve(reduced, n_null, y2)) return false;
    for (int r = 0; r < n_null; ++r) v[n_rows + r] = y2[r];
  }
  // R lambda = Q1'(r - H_FF u_F) = (Q'r)_1 - (Q'H_FF Q v)_1.
  for (int c = n_rows - 1; c >= 0; --c) {
    double t = q_rhs[c];
    for (int k = 0; k < n_free; ++k) t -= qhq[c][k] * v[k];
    for (int k = c + 1; k < n_rows; ++k) t -= r_factor[c][k] * lambda[k];
    lambda[c] = t / r_factor[c][c];
  }
  for (int r = 0; r < n_free; ++r) u_free[r] = v[r];
  apply_reflectors(reflector, n_free, n_rows, u_free);
  return true;
}

}  // namespace

EqualityQpOutcome solve_equality_qp(DenseBlock& h_ff, const double (&rhs)[kN],
                                    DenseBlock& a_transposed, const double (&target)[kN],
                                    int n_free, int n_rows, double (&u_free)[kN],
                                    double (&lambda)[kN]) {
  if (n_rows == 0) {
    for (int r = 0; r < n_free; ++r) u_free[r] = rhs[r];
    if (!cholesky_solve(h_ff, n_free, u_free)) return EqualityQpOutcome::kNotPositiveDefinite;
    return EqualityQpOutcome::kSolved;
  }
  double reflector[kN][kN], r_factor[kN][kN];
  if (!householder_qr(a_transposed, n_free, n_rows, reflector, r_factor))
    return EqualityQpOutcome::kDependentRows;
  double v[kN];  // u_F in Q coordinates: v = (y1, y2), R' y1 = target
  solve_r_transposed(r_factor, target, n_rows, v);
  // A' is no longer needed: its storage holds the reduced Hessian.
  const bool solved = (n_free - n_rows < n_rows)
                          ? solve_by_null_space_basis(h_ff, rhs, reflector, r_factor, n_free,
                                                      n_rows, a_transposed, v, u_free, lambda)
                          : solve_by_reflected_hessian(h_ff, rhs, reflector, r_factor, n_free,
                                                       n_rows, a_transposed, v, u_free, lambda);
  return solved ? EqualityQpOutcome::kSolved : EqualityQpOutcome::kNotPositiveDefinite;
}

}  // namespace needle::mpc::detail
