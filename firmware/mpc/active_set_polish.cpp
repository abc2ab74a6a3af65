#include "firmware/mpc/active_set_polish.hpp"

#include <cmath>
#include <cstdint>

#include "firmware/mpc/equality_qp.hpp"
#include "firmware/mpc/horizon_model.hpp"

namespace needle::mpc::detail {
namespace {

enum class PolishOutcome : std::uint8_t { kAccepted, kDependent, kRejected };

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

// Why an exact solve was rejected: a missing bound (blocking_input >= 0, its bound value) or a row
// whose multiplier has the wrong sign (wrong_sign_row >= 0); both -1 otherwise.
struct Rejection {
  int blocking_input = -1;
  double blocking_value = 0.0;
  int wrong_sign_row = -1;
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
// row c over the free inputs) and the rows' targets.
void build_equality_system(const JointProblem& p, const HorizonInputs& linear, const AlPoint& pt,
                           const ActiveSet& set, const HorizonInputs& u, double (&rhs)[kN],
                           DenseBlock& h_ff, DenseBlock& a_transposed, double (&target)[kN]) {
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
    for (int r = 0; r < set.n_free; ++r) a_transposed[c][r] = row_entry(i, set.free_index[r]);
  }
}

// A free input outside the box: the active set misses a bound. Reports the first bound met on
// the segment from pt.u (inside the box) to this solution, as a primal active-set step would.
bool find_blocking_input(const AlPoint& pt, const ActiveSet& set, const double (&u_free)[kN],
                         double a, Rejection& rejection) {
  double t_block = INFINITY;
  for (int r = 0; r < set.n_free; ++r) {
    const int k = set.free_index[r];
    if (std::fabs(u_free[r]) <= a * (1.0 + 1e-12)) continue;  // round-off at a degenerate vertex
    const double bound = u_free[r] > 0.0 ? a : -a;
    const double t = (bound - pt.u(k)) / (u_free[r] - pt.u(k));
    if (t < t_block) {
      t_block = t;
      rejection.blocking_input = k;
      rejection.blocking_value = bound;
    }
  }
  return rejection.blocking_input >= 0;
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
// non-zero excess at pt, except the `dropped` ones, as equalities (equality_qp.hpp). On
// rejection, `rejection` names a missing bound or a row whose multiplier has the wrong sign.
PolishOutcome solve_on_active_set(const JointProblem& p, const HorizonRows& rho_rows,
                                  const HorizonInputs& linear, const AlPoint& pt,
                                  const bool (&fixed)[kN], const bool (&dropped)[kStateRows],
                                  double tolerance, AlPoint& result, HorizonRows& y_out,
                                  Rejection& rejection) {
  rejection = Rejection{};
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
  build_equality_system(p, linear, pt, set, u, rhs, h_ff, a_transposed, target);
  double u_free[kN];
  double lambda[kN];
  const EqualityQpOutcome solved =
      solve_equality_qp(h_ff, rhs, a_transposed, target, set.n_free, set.n_rows, u_free, lambda);
  if (solved == EqualityQpOutcome::kDependentRows) return PolishOutcome::kDependent;
  if (solved != EqualityQpOutcome::kSolved) return PolishOutcome::kRejected;
  if (find_blocking_input(pt, set, u_free, a, rejection)) return PolishOutcome::kRejected;
  for (int r = 0; r < set.n_free; ++r) u(set.free_index[r]) = clamp(u_free[r], -a, a);
  HorizonRows y = HorizonRows::Zero();
  for (int c = 0; c < set.n_rows; ++c) y(set.row_index[c]) = lambda[c];
  HorizonRows rows;
  HorizonInputs objective_g, lagrangian_gradient;
  objective_gradient(p, u, rows, objective_g);
  adjoint_rows(y, lagrangian_gradient);
  lagrangian_gradient += objective_g;
  recover_run_multipliers(set.runs, y, lagrangian_gradient);
  rejection.wrong_sign_row = first_wrong_sign_row(pt, dropped, set.first_free, y);
  if (rejection.wrong_sign_row >= 0) return PolishOutcome::kRejected;
  // KKT test: feasibility of all rows, sign of the reduced gradient on the fixed bounds.
  if (max_row_violation(rows, p.row_limit) > gen::kPrimalTolerance) return PolishOutcome::kRejected;
  if (!assign_pinned_multipliers(p, pt, set, u, rows, tolerance, y, lagrangian_gradient))
    return PolishOutcome::kRejected;
  evaluate(p, rho_rows, y, u, result);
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
  // A missing bound (the iterate stalled just inside it) is added and the solve repeated, and a
  // row with a wrong-signed multiplier is dropped and the solve repeated (a dual active-set step;
  // typical: the last velocity row, active in the shifted warm start, inactive at the optimum).
  // At most kN attempts, of them at most kMaxRowDrops drops; the KKT test decides each attempt.
  constexpr int kMaxRowDrops = 3;
  int drops = 0;
  AlPoint base = pt;
  for (int attempt = 0; attempt < kN; ++attempt) {
    Rejection rejection;
    const PolishOutcome outcome = solve_on_active_set(p, rho_rows, linear, base, fixed, dropped,
                                                      tolerance, result, y_out, rejection);
    if (outcome == PolishOutcome::kAccepted) return true;
    if (rejection.blocking_input >= 0) {
      fixed[rejection.blocking_input] = true;
      base.u(rejection.blocking_input) = rejection.blocking_value;
    } else if (rejection.wrong_sign_row >= 0 && drops < kMaxRowDrops) {
      dropped[rejection.wrong_sign_row] = true;
      ++drops;
    } else {
      return false;
    }
  }
  return false;
}

}  // namespace needle::mpc::detail
