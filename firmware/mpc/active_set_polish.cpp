#include "firmware/mpc/active_set_polish.hpp"

#include <cmath>
#include <cstdint>

#include "firmware/mpc/dense_factorisation.hpp"
#include "firmware/mpc/horizon_model.hpp"

namespace needle::mpc::detail {
namespace {

enum class PolishOutcome : std::uint8_t { kAccepted, kDependent, kRejected };

// The exact solve: the equality-constrained QP on the free inputs.
//
// Null-space method on the free inputs F with the m active rows A (m <= |F|): QR of A' = Q R,
// u_F = Q (y1, y2) with R' y1 = t (the rows' targets) and (Q'H_FF Q)_22 y2 = (Q'r)_2 - (Q'H_FF
// Q)_21 y1, then R lambda = Q1'(r - H_FF u_F). The position rows near the end of the horizon are
// nearly dependent (q_k and q_{k+1} differ by Ts qd_k); a range-space (Schur complement A H^-1 A')
// solve squares their condition number and returned multipliers of the wrong sign and size.
enum class EqualityQpOutcome : std::uint8_t {
  kSolved,
  kDependentRows,        // the active rows are (numerically) linearly dependent
  kNotPositiveDefinite,  // H_FF or its reduction to the null space is not SPD
};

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
void form_null_space_basis(const DenseBlock& h_ff, const Reflectors& reflector, int n_free,
                           int n_rows, DenseBlock& work) {
  const int n_null = n_free - n_rows;
  for (int b = 0; b < n_null; ++b) {
    double* z = work[b];
    for (int r = 0; r < n_free; ++r) z[r] = 0.0;
    z[n_rows + b] = 1.0;
    apply_reflectors(reflector, n_rows, z);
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
                               const Reflectors& reflector, const DenseBlock& r_factor, int n_free,
                               int n_rows, DenseBlock& reduced, double (&v)[kN],
                               double (&u_free)[kN], double (&lambda)[kN]) {
  const int n_null = n_free - n_rows;
  double work[kN][kN];
  form_null_space_basis(h_ff, reflector, n_free, n_rows, work);
  double residual[kN];  // r - H_FF u_Y
  double u_y[kN];
  for (int r = 0; r < n_free; ++r) u_y[r] = r < n_rows ? v[r] : 0.0;
  apply_reflectors(reflector, n_rows, u_y);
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
  apply_reflectors(reflector, n_rows, u_free);
  double q_residual[kN];  // Q'(r - H_FF u_F)
  stationarity_residual(h_ff, rhs, u_free, n_free, q_residual);
  apply_reflectors_transposed(reflector, n_rows, q_residual);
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
void reflect_hessian(const DenseBlock& h_ff, const Reflectors& reflector, int n_free, int n_rows,
                     DenseBlock& qhq) {
  for (int r = 0; r < n_free; ++r)
    for (int c = 0; c <= r; ++c) qhq[r][c] = h_ff[r][c];
  for (int j = 0; j < n_rows; ++j) {
    const double* h = reflector.v[j];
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
                                const Reflectors& reflector, const DenseBlock& r_factor, int n_free,
                                int n_rows, DenseBlock& reduced, double (&v)[kN],
                                double (&u_free)[kN], double (&lambda)[kN]) {
  const int n_null = n_free - n_rows;
  double qhq[kN][kN];
  reflect_hessian(h_ff, reflector, n_free, n_rows, qhq);
  double q_rhs[kN];
  for (int r = 0; r < n_free; ++r) q_rhs[r] = rhs[r];
  apply_reflectors_transposed(reflector, n_rows, q_rhs);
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
  apply_reflectors(reflector, n_rows, u_free);
  return true;
}

// Solves H_FF u_F - r + A' lambda = 0, A u_F = t for n_free inputs and n_rows <= n_free rows.
// h_ff: the full n_free x n_free block (overwritten when n_rows = 0); rhs = r; a_transposed: A'
// stored as in householder_qr (row c = active row c over the free inputs; overwritten), non-zero
// in its first row_support[c] entries only; target = t.
EqualityQpOutcome solve_equality_qp(DenseBlock& h_ff, const double (&rhs)[kN],
                                    DenseBlock& a_transposed, const int (&row_support)[kN],
                                    const double (&target)[kN], int n_free, int n_rows,
                                    double (&u_free)[kN], double (&lambda)[kN]) {
  if (n_rows == 0) {
    for (int r = 0; r < n_free; ++r) u_free[r] = rhs[r];
    if (!cholesky_solve(h_ff, n_free, u_free)) return EqualityQpOutcome::kNotPositiveDefinite;
    return EqualityQpOutcome::kSolved;
  }
  Reflectors reflector;
  double r_factor[kN][kN];
  if (!householder_qr(a_transposed, n_free, n_rows, row_support, reflector, r_factor))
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

// Runs of consecutive velocity rows active at the same limit, qd_k = ... = qd_e = +-qd_max (stages
// k..e, k not pinned, none of u_{k+1}..u_e at a bound): they hold iff row k holds and
// u_{k+1} = ... = u_e = 0 (qd_{m+1} = qd_m + Ts u_m). The exact solve keeps row k as an equality
// and fixes those inputs at zero: while cruising on a velocity limit the QR shrinks from ~29 rows
// to one. Same feasible set, hence the same optimum; only the multipliers are expressed
// differently and are mapped back (recover_run_multipliers).
struct VelocityRuns {
  bool zero_input[kN];
  bool eliminated_row[kStateRows];
  int first_stage[kN], last_stage[kN];
  int count = 0;
};

void find_velocity_runs(const AlPoint& pt, const bool (&fixed)[kN],
                        const bool (&dropped)[kStateRows], int first_free, VelocityRuns& runs) {
  for (int k = 0; k < kN; ++k) runs.zero_input[k] = false;
  for (int i = 0; i < kStateRows; ++i) runs.eliminated_row[i] = false;
  runs.count = 0;
  auto active = [&](int stage) {
    return pt.excess(2 * stage + 1) != 0.0 && !dropped[2 * stage + 1];
  };
  for (int k = first_free; k < kN;) {
    if (!active(k)) {
      ++k;
      continue;
    }
    const bool upper = pt.excess(2 * k + 1) > 0.0;
    int e = k;
    while (e + 1 < kN && active(e + 1) && (pt.excess(2 * e + 3) > 0.0) == upper && !fixed[e + 1])
      ++e;
    if (e > k) {
      for (int m = k + 1; m <= e; ++m) {
        runs.zero_input[m] = true;
        runs.eliminated_row[2 * m + 1] = true;
      }
      runs.first_stage[runs.count] = k;
      runs.last_stage[runs.count] = e;
      ++runs.count;
    }
    k = e + 1;
  }
}

// Multipliers of the original rows from the solve with the runs eliminated: with g the Lagrangian
// gradient of the kept rows, input m = e..k+1 (zero, not at a bound) needs g_m = 0, and of the
// run rows only stages >= m reach it (entry Ts), so lambda_m = -g_m / Ts from the last stage down;
// the kept row k gives up their sum (the free inputs u_0..u_k see the run rows' sum, entry Ts).
void recover_run_multipliers(const VelocityRuns& runs, HorizonRows& y,
                             HorizonInputs& lagrangian_gradient) {
  for (int r = 0; r < runs.count; ++r) {
    const int k = runs.first_stage[r];
    double sum = 0.0;
    for (int m = runs.last_stage[r]; m > k; --m) {
      const double lambda = -lagrangian_gradient(m) / kTs;
      y(2 * m + 1) = lambda;
      sum += lambda;
      for (int l = 0; l <= m; ++l) lagrangian_gradient(l) += kTs * lambda;
    }
    y(2 * k + 1) -= sum;
    for (int l = 0; l <= k; ++l) lagrangian_gradient(l) -= kTs * sum;
  }
}

// The free inputs, the equality rows and the pinned rows of one exact solve.
struct ActiveSet {
  VelocityRuns runs;
  int free_index[kN], row_index[kStateRows], pinned_index[kStateRows];
  int n_free = 0, n_rows = 0, n_pinned = 0;
  int first_free = kN;
};

// Why an exact solve was rejected: a constraint the segment from the iterate to the solution
// meets first (a free input's bound, blocking_input >= 0 with its bound value, or a row the
// solution leaves, blocking_row >= 0 with the side it leaves on; blocking_t is where on the
// segment, and the solution is kept so the caller can move there), or a row whose multiplier has
// the wrong sign (wrong_sign_row >= 0); all -1 otherwise.
struct Rejection {
  int blocking_input = -1;
  double blocking_value = 0.0;
  int blocking_row = -1;
  double blocking_side = 0.0;
  double blocking_t = 0.0;
  HorizonInputs solution_u;
  HorizonRows solution_rows;
  int wrong_sign_row = -1;

  void clear() {
    blocking_input = blocking_row = wrong_sign_row = -1;
    blocking_value = blocking_side = blocking_t = 0.0;
  }
};

void select_active_set(const AlPoint& pt, const bool (&fixed)[kN],
                       const bool (&dropped)[kStateRows], ActiveSet& set) {
  set.n_free = 0;
  set.n_rows = 0;
  set.n_pinned = 0;
  set.first_free = kN;
  for (int k = 0; k < kN && set.first_free == kN; ++k)
    if (!fixed[k]) set.first_free = k;
  find_velocity_runs(pt, fixed, dropped, set.first_free, set.runs);
  for (int k = 0; k < kN; ++k)
    if (!fixed[k] && !set.runs.zero_input[k]) set.free_index[set.n_free++] = k;
  // Rows that depend on fixed inputs only (q_k, qd_k with u_0..u_{k-1} all at bounds) are met or
  // not by the bounds alone; they leave the equality system and get their multiplier afterwards.
  for (int i = 0; i < kStateRows; ++i) {
    if (pt.excess(i) == 0.0 || dropped[i] || set.runs.eliminated_row[i]) continue;
    if (row_stage(i) < set.first_free)
      set.pinned_index[set.n_pinned++] = i;
    else
      set.row_index[set.n_rows++] = i;
  }
}

// The equality system of the free inputs, given u with the free inputs at zero: rhs
// r = -(f + H u_fixed)_F (stationarity H_FF u_F - r + A' lambda = 0), H_FF, A' (row c = active
// row c over the free inputs, which depends on the first row_support[c] of them: those up to its
// stage) and the rows' targets.
void build_equality_system(const JointProblem& p, const HorizonInputs& linear, const AlPoint& pt,
                           const ActiveSet& set, const HorizonInputs& u, double (&rhs)[kN],
                           DenseBlock& h_ff, DenseBlock& a_transposed, int (&row_support)[kN],
                           double (&target)[kN]) {
  HorizonRows rows0;  // rows with the free inputs at zero
  forced_rows(u, rows0);
  rows0 += p.free_response;
  const RowMajorHessian hessian(gen::kHessian);
  const HorizonInputs hu = hessian * u;
  for (int r = 0; r < set.n_free; ++r) {
    rhs[r] = -(linear(set.free_index[r]) + hu(set.free_index[r]));
    for (int c = 0; c < set.n_free; ++c)
      h_ff[r][c] = gen::kHessian[set.free_index[r] * kN + set.free_index[c]];
  }
  for (int c = 0; c < set.n_rows; ++c) {
    const int i = set.row_index[c];
    target[c] = (pt.excess(i) > 0.0 ? p.row_limit(i) : -p.row_limit(i)) - rows0(i);
    int support = 0;
    while (support < set.n_free && set.free_index[support] <= row_stage(i)) ++support;
    row_support[c] = support;
    for (int r = 0; r < set.n_free; ++r) a_transposed[c][r] = row_entry(i, set.free_index[r]);
  }
}

// The solution u (free inputs not clamped) leaves the box or a row's limits: the active set misses
// a constraint. Reports the first one met on the segment from the iterate pt (inside the box, its
// rows within their limits up to the solver's tolerance) to u, as a primal active-set step would:
// moving there and adding it lowers the objective, which is what ends the sequence of steps.
bool find_blocking_constraint(const JointProblem& p, const AlPoint& pt, const ActiveSet& set,
                              const bool (&dropped)[kStateRows], const HorizonInputs& u,
                              const HorizonRows& rows, Rejection& rejection) {
  const double a = p.input_limit;
  double t_block = INFINITY;
  for (int r = 0; r < set.n_free; ++r) {
    const int k = set.free_index[r];
    if (std::fabs(u(k)) <= a * (1.0 + 1e-12)) continue;  // round-off at a degenerate vertex
    const double bound = u(k) > 0.0 ? a : -a;
    const double t = (bound - pt.u(k)) / (u(k) - pt.u(k));
    if (t < t_block) {
      t_block = t;
      rejection.blocking_input = k;
      rejection.blocking_value = bound;
    }
  }
  bool set_row_violated = false;
  for (int i = 0; i < kStateRows; ++i) {
    const double m = p.row_limit(i);
    if (!(std::fabs(rows(i)) > m + gen::kPrimalTolerance)) continue;
    if (pt.excess(i) != 0.0 && !dropped[i]) {  // in the set (a pinned row the bounds break)
      set_row_violated = true;
      continue;
    }
    const double side = rows(i) > 0.0 ? 1.0 : -1.0;
    const double to_limit = side * m - pt.rows(i);  // along the side: > 0 while inside
    const double t = side * to_limit <= 0.0 ? 0.0 : to_limit / (rows(i) - pt.rows(i));
    if (t < t_block) {
      t_block = t;
      rejection.blocking_input = -1;
      rejection.blocking_row = i;
      rejection.blocking_side = side;
    }
  }
  if (set_row_violated) {
    rejection.clear();
    return true;
  }
  if (!(t_block < INFINITY)) return false;
  rejection.blocking_t = t_block;
  rejection.solution_u = u;
  rejection.solution_rows = rows;
  return true;
}

// Multiplier signs of the equality rows (and the eliminated run rows), in row order: the first
// row with a wrong-sign multiplier, or -1.
int first_wrong_sign_row(const AlPoint& pt, const bool (&dropped)[kStateRows], int first_free,
                         const HorizonRows& y) {
  for (int i = 0; i < kStateRows; ++i) {
    if (pt.excess(i) == 0.0 || dropped[i] || row_stage(i) < first_free) continue;
    if (y(i) * (pt.excess(i) > 0.0 ? 1.0 : -1.0) < 0.0) return i;
  }
  return -1;
}

// Pinned row i against the bound conditions of its fixed inputs k_first..row_stage(i): each gives
// a half-line for its multiplier; lambda_i is the feasible value nearest zero. False if the
// half-lines do not meet or complementarity fails.
bool pinned_row_multiplier(const JointProblem& p, const AlPoint& pt, const HorizonInputs& u,
                           const HorizonRows& rows, const HorizonInputs& lagrangian_gradient, int i,
                           int k_first, double& lambda_i) {
  const double a = p.input_limit;
  const double sign = pt.excess(i) > 0.0 ? 1.0 : -1.0;
  double lo = sign > 0.0 ? 0.0 : -INFINITY, hi = sign > 0.0 ? INFINITY : 0.0;
  for (int k = k_first; k <= row_stage(i); ++k) {
    const double s_ik = row_entry(i, k);
    if (s_ik == 0.0) continue;
    // At the upper bound g_k + lambda s_ik <= 0, at the lower bound >= 0.
    const double bound = -lagrangian_gradient(k) / s_ik;
    const bool upper_side = (u(k) >= a) == (s_ik > 0.0);
    if (upper_side)
      hi = std::fmin(hi, bound);
    else
      lo = std::fmax(lo, bound);
  }
  // Complementarity: a pinned row strictly inside its limit must carry no multiplier.
  const bool consistent =
      lo <= hi &&
      (std::fabs(rows(i)) >= p.row_limit(i) - gen::kPrimalTolerance || (lo <= 0.0 && 0.0 <= hi));
  lambda_i = clamp(0.0, lo, hi);
  return consistent;
}

// A pinned row's multiplier only enters the bound conditions of the fixed inputs it depends on
// (the rows are at a degenerate vertex): each gives a half-line for it; take the feasible value
// nearest zero. Pass 0 takes the rows in order, each against all its fixed inputs (exact for one
// pinned row); pass 1 (several pinned rows) goes from the last stage down, each row against the
// inputs no lower pinned row reaches, so that lower rows correct the earlier inputs (a triangular
// choice). The projected-gradient test decides; true if accepted (y, lagrangian_gradient updated).
bool assign_pinned_multipliers(const JointProblem& p, const AlPoint& pt, const ActiveSet& set,
                               const HorizonInputs& u, const HorizonRows& rows, double tolerance,
                               HorizonRows& y, HorizonInputs& lagrangian_gradient) {
  const HorizonInputs base_gradient = lagrangian_gradient;
  const HorizonRows base_y = y;
  bool accepted = false;
  for (int pass = 0; pass < 2 && !accepted; ++pass) {
    if (pass == 1 && set.n_pinned < 2) break;
    lagrangian_gradient = base_gradient;
    y = base_y;
    bool consistent = true;
    for (int n = 0; n < set.n_pinned && consistent; ++n) {
      const int c = pass == 0 ? n : set.n_pinned - 1 - n;
      const int i = set.pinned_index[c];
      const int k_first = (pass == 1 && c > 0) ? row_stage(set.pinned_index[c - 1]) + 1 : 0;
      double lambda_i = 0.0;
      consistent = pinned_row_multiplier(p, pt, u, rows, lagrangian_gradient, i, k_first, lambda_i);
      y(i) = lambda_i;
      for (int k = 0; k <= row_stage(i); ++k) lagrangian_gradient(k) += lambda_i * row_entry(i, k);
    }
    accepted =
        consistent && projected_gradient_norm(u, lagrangian_gradient, p.input_limit) <= tolerance;
  }
  return accepted;
}

// One exact solve with the inputs marked in `fixed` held at their bounds and the rows with a
// non-zero excess at pt, except the `dropped` ones, as equalities (solve_equality_qp). On
// rejection, `rejection` names a missing bound or a row whose multiplier has the wrong sign.
PolishOutcome solve_on_active_set(const JointProblem& p, const HorizonRows& rho_rows,
                                  const HorizonInputs& linear, const AlPoint& pt,
                                  const bool (&fixed)[kN], const bool (&dropped)[kStateRows],
                                  double tolerance, AlPoint& result, HorizonRows& y_out,
                                  Rejection& rejection) {
  rejection.clear();
  const double a = p.input_limit;
  ActiveSet set;
  select_active_set(pt, fixed, dropped, set);
  if (set.n_rows > set.n_free) return PolishOutcome::kDependent;
  HorizonInputs u = pt.u;
  for (int r = 0; r < set.n_free; ++r) u(set.free_index[r]) = 0.0;
  for (int k = 0; k < kN; ++k)
    if (set.runs.zero_input[k]) u(k) = 0.0;
  double rhs[kN], target[kN];
  double h_ff[kN][kN], a_transposed[kN][kN];
  int row_support[kN];
  build_equality_system(p, linear, pt, set, u, rhs, h_ff, a_transposed, row_support, target);
  double u_free[kN];
  double lambda[kN];
  const EqualityQpOutcome solved = solve_equality_qp(h_ff, rhs, a_transposed, row_support, target,
                                                     set.n_free, set.n_rows, u_free, lambda);
  if (solved == EqualityQpOutcome::kDependentRows) return PolishOutcome::kDependent;
  if (solved != EqualityQpOutcome::kSolved) return PolishOutcome::kRejected;
  HorizonRows rows;
  bool outside_box = false;
  for (int r = 0; r < set.n_free; ++r) outside_box = outside_box || std::fabs(u_free[r]) > a;
  if (outside_box) {  // the rows at the unclamped solution, for the segment to it
    HorizonInputs u_star = u;
    for (int r = 0; r < set.n_free; ++r) u_star(set.free_index[r]) = u_free[r];
    forced_rows(u_star, rows);
    rows += p.free_response;
    if (find_blocking_constraint(p, pt, set, dropped, u_star, rows, rejection))
      return PolishOutcome::kRejected;
  }
  for (int r = 0; r < set.n_free; ++r) u(set.free_index[r]) = clamp(u_free[r], -a, a);
  HorizonInputs objective_g, lagrangian_gradient;
  objective_gradient(p, u, rows, objective_g);
  HorizonRows y = HorizonRows::Zero();
  for (int c = 0; c < set.n_rows; ++c) y(set.row_index[c]) = lambda[c];
  adjoint_rows(y, lagrangian_gradient);
  lagrangian_gradient += objective_g;
  recover_run_multipliers(set.runs, y, lagrangian_gradient);
  rejection.wrong_sign_row = first_wrong_sign_row(pt, dropped, set.first_free, y);
  if (rejection.wrong_sign_row >= 0) return PolishOutcome::kRejected;
  // KKT test: feasibility of all rows (a missing row is added as above), the multipliers' signs,
  // the sign of the reduced gradient on the fixed bounds.
  if (find_blocking_constraint(p, pt, set, dropped, u, rows, rejection))
    return PolishOutcome::kRejected;
  if (!assign_pinned_multipliers(p, pt, set, u, rows, tolerance, y, lagrangian_gradient))
    return PolishOutcome::kRejected;
  evaluate(p, rho_rows, y.cwiseQuotient(rho_rows), u, result);
  y_out = y;
  return PolishOutcome::kAccepted;
}

}  // namespace

bool polish_active_set(const JointProblem& p, const HorizonRows& rho_rows,
                       const HorizonInputs& linear, const AlPoint& pt, double tolerance,
                       AlPoint& result, HorizonRows& y_out) {
  bool fixed[kN];
  for (int k = 0; k < kN; ++k) fixed[k] = std::fabs(pt.u(k)) >= p.input_limit;
  bool dropped[kStateRows];
  for (int i = 0; i < kStateRows; ++i) dropped[i] = false;
  // A missing bound (the iterate stalled just inside it) or row (the solution leaves it: a joint
  // held on its position limit, whose iterate has rows 1e-7 inside between the active ones) is
  // added and the solve repeated, and a row with a wrong-signed multiplier is dropped and the
  // solve repeated (a dual active-set step; typical: the last velocity row, active in the
  // shifted warm start, inactive at the optimum). At most kN attempts; the KKT test decides each.
  AlPoint base = pt;
  for (int attempt = 0; attempt < kN; ++attempt) {
    Rejection rejection;
    const PolishOutcome outcome = solve_on_active_set(p, rho_rows, linear, base, fixed, dropped,
                                                      tolerance, result, y_out, rejection);
    if (outcome == PolishOutcome::kAccepted) return true;
    if (rejection.blocking_input >= 0 || rejection.blocking_row >= 0) {
      // Move to where the segment meets the constraint and add it (a primal active-set step).
      const double t = rejection.blocking_t;
      base.u += t * (rejection.solution_u - base.u);
      base.rows += t * (rejection.solution_rows - base.rows);
      if (rejection.blocking_input >= 0) {
        fixed[rejection.blocking_input] = true;
        base.u(rejection.blocking_input) = rejection.blocking_value;
      } else {
        // The row joins the equalities on the side the solution leaves it: marked by a non-zero
        // excess, what selects the rows and their sides (a dropped row may return).
        const int i = rejection.blocking_row;
        base.excess(i) = rejection.solution_rows(i) - rejection.blocking_side * p.row_limit(i);
        dropped[i] = false;
      }
    } else if (rejection.wrong_sign_row >= 0) {
      dropped[rejection.wrong_sign_row] = true;
    } else {
      return false;
    }
  }
  return false;
}

}  // namespace needle::mpc::detail
