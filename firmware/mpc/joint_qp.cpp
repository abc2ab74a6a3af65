#include "firmware/mpc/joint_qp.hpp"

#include <cmath>

#include "firmware/mpc/horizon_model.hpp"
#include "firmware/mpc/qp_certificate.hpp"

namespace needle::mpc {
namespace {

namespace gen = generated;
constexpr int kN = kHorizon;
constexpr double kTs = gen::kSamplePeriod_s;
constexpr double kHalfTs2 = 0.5 * kTs * kTs;
constexpr double kArmijo = 1e-4;
constexpr double kKinkBand = 1e-9;
constexpr int kMaxStalledSteps = 4;  // Newton steps without a new best value before handing over

double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }
// std::fmax(acc, v) for a non-NaN accumulator (a NaN v is ignored, as by fmax), inlined: libm's
// fmax was a call per row and input.
double max_of(double acc, double v) { return v > acc ? v : acc; }

using detail::adjoint_rows;
using detail::forced_rows;
using detail::objective_gradient;

// Row i of S (q rows use Gamma_q, qd rows Gamma_v, braking rows Gamma_q + c_e Gamma_v of stage N);
// only entries 0..row_stage(i) are non-zero.
double row_entry(int row, int input) {
  const int k = row_stage(row);
  if (input > k) return 0.0;
  if (row >= kStageRows)
    return gen::kGammaQ[k * kN + input] +
           gen::kBrakingLookahead_s[row - kStageRows] * gen::kGammaV[k * kN + input];
  return (row % 2 == 0) ? gen::kGammaQ[k * kN + input] : gen::kGammaV[k * kN + input];
}

// Augmented Lagrangian of the state rows at U: value (without constants), gradient, rows.
struct AlPoint {
  HorizonInputs u;
  HorizonRows rows;    // s(U)
  HorizonRows excess;  // z - Pi(z), z = s + y / rho
  HorizonInputs gradient;
  double value = 0.0;
};

void evaluate(const JointProblem& p, const HorizonRows& rho_rows, const HorizonRows& y,
              const HorizonInputs& u, AlPoint& pt) {
  pt.u = u;
  forced_rows(u, pt.rows);
  pt.rows += p.free_response;
  HorizonRows a;
  double value = 0.0;
  for (int i = 0; i < kStateRows; ++i) {
    const double e = pt.rows(i) - p.reference(i);
    const double rho = rho_rows(i);
    const double z = pt.rows(i) + y(i) / rho;
    const double excess = z - clamp(z, -p.row_limit(i), p.row_limit(i));
    pt.excess(i) = excess;
    value += p.row_weight(i) * e * e + 0.5 * rho * excess * excess;
    a(i) = 2.0 * p.row_weight(i) * e + rho * excess;
  }
  adjoint_rows(a, pt.gradient);
  for (int k = 0; k < kN; ++k) {
    const double eu = u(k) - p.input_reference(k);
    value += gen::kInputWeight * eu * eu;
    pt.gradient(k) += 2.0 * gen::kInputWeight * eu;
  }
  pt.value = value;
}

// max |projected gradient| over the input box.
double projected_gradient_norm(const HorizonInputs& u, const HorizonInputs& g, double a) {
  double worst = 0.0;
  for (int k = 0; k < kN; ++k) {
    double pg = g(k);
    if (u(k) >= a && pg < 0.0) pg = 0.0;   // at the upper bound, g <= 0 is optimal
    if (u(k) <= -a && pg > 0.0) pg = 0.0;  // at the lower bound, g >= 0 is optimal
    worst = max_of(worst, std::fabs(pg));
  }
  return worst;
}

double max_row_violation(const HorizonRows& rows, const HorizonRows& limit) {
  double worst = 0.0;
  for (int i = 0; i < kStateRows; ++i) worst = max_of(worst, std::fabs(rows(i)) - limit(i));
  return worst;
}

// In-place Cholesky of the leading n x n block (lower triangle) and solve; false if not SPD.
bool cholesky_solve(double (&m)[kN][kN], int n, double (&rhs)[kN]) {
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

// Householder QR of the n x m matrix A (n >= m), stored transposed (column c of A in row c of
// `at`, so every loop below runs over contiguous memory): reflector j (unit 2-norm, entries
// j..n-1) in row j of `reflector`, R in r_factor. False if a column is (numerically) dependent.
bool householder_qr(double (&at)[kN][kN], int n, int m, double (&reflector)[kN][kN],
                    double (&r_factor)[kN][kN]) {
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
void apply_reflectors_transposed(const double (&reflector)[kN][kN], int n, int m, double* x) {
  for (int j = 0; j < m; ++j) {
    double dot = 0.0;
    for (int r = j; r < n; ++r) dot += reflector[j][r] * x[r];
    for (int r = j; r < n; ++r) x[r] -= 2.0 * dot * reflector[j][r];
  }
}
void apply_reflectors(const double (&reflector)[kN][kN], int n, int m, double* x) {
  for (int j = m - 1; j >= 0; --j) {
    double dot = 0.0;
    for (int r = j; r < n; ++r) dot += reflector[j][r] * x[r];
    for (int r = j; r < n; ++r) x[r] -= 2.0 * dot * reflector[j][r];
  }
}

HorizonInputs project_box(const HorizonInputs& u, double a) { return u.cwiseMax(-a).cwiseMin(a); }

// Minimiser of phi(U + t d) over t in [0, t_max] (see projected_newton_step): the zero of the
// piecewise-linear, non-decreasing slope, or t_max when the slope stays negative. The slope at a
// point is evaluated directly (not accumulated along the walk): phi'(t) = slope0 + t curvature_v
// + sum_i rho_i (excess_i(t) - excess_i(0)) sd_i.
double exact_ray_minimiser(const JointProblem& p, const HorizonRows& rho_rows, const HorizonRows& y,
                           const AlPoint& pt, const HorizonRows& sd, double slope0,
                           double curvature_v, double t_max) {
  double breakpoint[2 * kStateRows + 1];  // two per row and t_max
  int n_break = 0;
  for (int i = 0; i < kStateRows; ++i) {
    if (sd(i) == 0.0) continue;
    const double z = pt.rows(i) + y(i) / rho_rows(i);
    const double m = p.row_limit(i);
    const double t_low = (-m - z) / sd(i), t_high = (m - z) / sd(i);
    if (t_low > 0.0 && t_low < t_max) breakpoint[n_break++] = t_low;
    if (t_high > 0.0 && t_high < t_max) breakpoint[n_break++] = t_high;
  }
  // Insertion sort (at most 120 entries, usually a handful).
  for (int b = 1; b < n_break; ++b) {
    const double t = breakpoint[b];
    int c = b - 1;
    for (; c >= 0 && breakpoint[c] > t; --c) breakpoint[c + 1] = breakpoint[c];
    breakpoint[c + 1] = t;
  }
  breakpoint[n_break++] = t_max;
  auto slope = [&](double t) {
    double v = slope0 + t * curvature_v;
    for (int i = 0; i < kStateRows; ++i) {
      if (sd(i) == 0.0) continue;
      const double rho = rho_rows(i);
      const double z = pt.rows(i) + y(i) / rho + t * sd(i);
      const double excess = z - clamp(z, -p.row_limit(i), p.row_limit(i));
      v += rho * (excess - pt.excess(i)) * sd(i);
    }
    return v;
  };
  // Find the first breakpoint with a positive slope by bisection over the sorted list (the slope
  // is non-decreasing), then the zero on the linear piece before it.
  if (!(slope(t_max) > 0.0)) return t_max;
  int lo_b = -1,
      hi_b = n_break - 1;  // slope(breakpoint[lo_b]) <= 0 (lo_b = -1: t = 0), slope(hi_b) > 0
  double v_lo = slope0, v_hi = slope(t_max);
  while (hi_b - lo_b > 1) {
    const int mid = (lo_b + hi_b) / 2;
    const double v = slope(breakpoint[mid]);
    if (v > 0.0) {
      hi_b = mid;
      v_hi = v;
    } else {
      lo_b = mid;
      v_lo = v;
    }
  }
  const double t_lo = lo_b < 0 ? 0.0 : breakpoint[lo_b], t_hi = breakpoint[hi_b];
  // Linear on [t_lo, t_hi]: v_lo <= 0 < v_hi.
  double t = t_lo - v_lo * (t_hi - t_lo) / (v_hi - v_lo);
  t = clamp(t, t_lo, t_hi);
  return t;
}

struct PenaltySums {
  double a1[kN], a2[kN], v0[kN];
  double braking[kBrakingRows];  // rho of the penalised braking rows, 0 for the others
};
constexpr double kTs4 = kTs * kTs * kTs * kTs;

// One projected Newton step on the augmented Lagrangian; false if no descent was possible.
bool projected_newton_step(const JointProblem& p, const HorizonRows& rho_rows, const HorizonRows& y,
                           AlPoint& pt, AlPoint& trial) {
  const double a = p.input_limit;
  // Bounds that are (almost) active with the gradient pushing outwards stay fixed.
  double width = 0.0;
  for (int k = 0; k < kN; ++k)
    width = max_of(
        width,
        std::fabs(pt.u(k) - clamp(pt.u(k) - pt.gradient(k) / gen::kHessianLipschitz, -a, a)));
  const double epsilon = std::fmin(0.01 * a, width);
  bool fixed[kN];
  for (int k = 0; k < kN; ++k)
    fixed[k] = (pt.u(k) >= a - epsilon && pt.gradient(k) < 0.0) ||
               (pt.u(k) <= -a + epsilon && pt.gradient(k) > 0.0);
  // Stage sums of the penalised rows' penalties (the face Hessian below). Rows on (or within
  // round-off of) their kink count as penalised: the exact ray search lands iterates on kinks,
  // and leaving such a row out made the next Newton step overshoot it and stall at a zero step.
  PenaltySums penalty_sums;
  bool any_braking = false;
  for (int e = 0; e < kBrakingRows; ++e) {
    const int i = kStageRows + e;
    const double z = pt.rows(i) + y(i) / rho_rows(i);
    const bool penalised =
        !(pt.excess(i) == 0.0 && std::fabs(z) < p.row_limit(i) * (1.0 - kKinkBand));
    penalty_sums.braking[e] = penalised ? rho_rows(i) : 0.0;
    any_braking = any_braking || penalised;
  }
  {
    double r0 = 0.0, a1 = 0.0, a2 = 0.0, v0 = 0.0;
    for (int k = kN - 1; k >= 0; --k) {
      double rq = 0.0, rv = 0.0;
      for (int q = 0; q < 2; ++q) {
        const int i = 2 * k + q;
        const double rho = rho_rows(i);
        const double z = pt.rows(i) + y(i) / rho;
        if (pt.excess(i) == 0.0 && std::fabs(z) < p.row_limit(i) * (1.0 - kKinkBand)) continue;
        (q == 0 ? rq : rv) = rho;
      }
      // Values at k + 1 -> k: A2 += 2 A1 + R0 (shift by one stage) before A1 += R0.
      a2 += 2.0 * a1 + r0 + 0.25 * rq;
      a1 += r0 + 0.5 * rq;
      r0 += rq;
      v0 += rv;
      penalty_sums.a1[k] = a1;
      penalty_sums.a2[k] = a2;
      penalty_sums.v0[k] = v0;
    }
  }
  HorizonInputs direction;
  double t_max = 1.0;
  // A free input sitting on its bound whose Newton step points outwards blocks the ray: fix it
  // and recompute (at most N times).
  for (int attempt = 0; attempt <= kN; ++attempt) {
    int free_index[kN];
    int n_free = 0;
    for (int k = 0; k < kN; ++k)
      if (!fixed[k]) free_index[n_free++] = k;
    // Face Hessian of the current piece: H + sum over penalised rows of rho_i s_i s_i'.
    double m[kN][kN];
    double step[kN];
    for (int r = 0; r < n_free; ++r) {
      for (int c = 0; c <= r; ++c) m[r][c] = gen::kHessian[free_index[r] * kN + free_index[c]];
      step[r] = -pt.gradient(free_index[r]);
    }
    // The penalised rows enter through stage sums (row structure of S: q_{k+1} has
    // Ts^2 (k - j + 1/2), qd_{k+1} has Ts for inputs j <= k), so for inputs j <= l
    //   sum_i rho_i s_ij s_il = Ts^2 V0(l) + Ts^4 (A2(l) + (l - j) A1(l)),
    // V0(l) = sum_{k>=l} rho_qd_k, A1(l) = sum_{k>=l} rho_q_k (k - l + 1/2), A2 the same with the
    // square: O(N^2) instead of one rank-one update per penalised row. All terms are non-negative.
    for (int r = 0; r < n_free; ++r) {
      const int l = free_index[r];
      const double v0 = kTs * kTs * penalty_sums.v0[l];
      const double a1 = kTs4 * penalty_sums.a1[l], a2 = kTs4 * penalty_sums.a2[l];
      for (int c = 0; c <= r; ++c) m[r][c] += v0 + a2 + static_cast<double>(l - free_index[c]) * a1;
    }
    // Penalised braking rows: one rank-one term rho_e b_e b_e' each (b_e depends on every input).
    if (any_braking) {
      for (int e = 0; e < kBrakingRows; ++e) {
        if (penalty_sums.braking[e] == 0.0) continue;
        double b[kN];
        for (int r = 0; r < n_free; ++r) b[r] = row_entry(kStageRows + e, free_index[r]);
        for (int r = 0; r < n_free; ++r)
          for (int c = 0; c <= r; ++c) m[r][c] += penalty_sums.braking[e] * b[r] * b[c];
      }
    }
    if (n_free > 0 && !cholesky_solve(m, n_free, step)) return false;
    direction.setZero();
    for (int r = 0; r < n_free; ++r) direction(free_index[r]) = step[r];
    if (attempt == 0) {
      // The full projected step (with the fixed inputs pushed along -g) changes many bounds at
      // once; keep it if it decreases phi enough (Armijo along the projection arc).
      HorizonInputs full = direction;
      for (int k = 0; k < kN; ++k)
        if (fixed[k]) full(k) = -pt.gradient(k) / gen::kHessianLipschitz;
      evaluate(p, rho_rows, y, project_box(pt.u + full, a), trial);
      const double slack = 1e-14 * (std::fabs(pt.value) + 1.0);
      if (trial.value <= pt.value + kArmijo * pt.gradient.dot(trial.u - pt.u) + slack) {
        pt = trial;
        return true;
      }
    }
    t_max = 1.0;
    bool blocked = false;
    for (int k = 0; k < kN; ++k) {
      double tk = 1.0;
      if (direction(k) > 0.0) tk = (a - pt.u(k)) / direction(k);
      if (direction(k) < 0.0) tk = (-a - pt.u(k)) / direction(k);
      if (tk <= 1e-14) {
        fixed[k] = true;
        blocked = true;
      }
      t_max = std::fmin(t_max, tk);
    }
    if (!blocked) break;
  }
  if (!(t_max > 0.0)) return false;
  // Exact minimiser along the ray inside the box: phi is a convex piecewise quadratic along it,
  // so bisection on its monotone derivative.
  HorizonRows sd;
  forced_rows(direction, sd);
  const double slope0 = pt.gradient.dot(direction);
  if (!(slope0 < 0.0)) return false;
  double curvature_v = 2.0 * gen::kInputWeight * direction.squaredNorm();  // d'Hd of V alone
  for (int i = 0; i < kStateRows; ++i) curvature_v += 2.0 * p.row_weight(i) * sd(i) * sd(i);
  // phi'(t) = slope0 + t d'Hd + sum_i rho_i (excess_i(t) - excess_i(0)) sd_i is piecewise linear
  // and non-decreasing; its pieces end where a row's z_i(t) = z_i + t sd_i meets -m_i or m_i (at
  // most two breakpoints per row). The exact zero is found by walking the sorted breakpoints and
  // solving the linear piece that changes sign (instead of a bisection of up to 60 evaluations).
  double lo = exact_ray_minimiser(p, rho_rows, y, pt, sd, slope0, curvature_v, t_max);
  if (!(lo > 0.0)) return false;
  evaluate(p, rho_rows, y, project_box(pt.u + lo * direction, a), trial);
  // A step without strict decrease is a stall: hand over to the multiplier update and the polish.
  if (!(trial.value < pt.value - 1e-15 * std::fabs(pt.value))) return false;
  pt = trial;
  return true;
}

// Exact solve on the active set the augmented Lagrangian has identified (bounds at the box,
// rows with a non-zero multiplier estimate as equalities), accepted only if it passes the KKT
// test: box and rows feasible, multipliers of the right sign, projected Lagrangian gradient small.
//
// Null-space method on the free inputs F with the m active rows A (m <= |F|): QR of A' = Q R,
// u_F = Q (y1, y2) with R' y1 = t (the rows' targets) and (Q'H_FF Q)_22 y2 = (Q'r)_2 - (Q'H_FF
// Q)_21 y1, then R lambda = Q1'(r - H_FF u_F). The position rows near the end of the horizon are
// nearly dependent (q_k and q_{k+1} differ by Ts qd_k); a range-space (Schur complement A H^-1 A')
// solve squares their condition number and returned multipliers of the wrong sign and size.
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

// One exact solve with the inputs marked in `fixed` held at their bounds and the rows with a
// non-zero excess at pt, except the `dropped` ones, as equalities. On rejection, blocking_input
// names a missing bound or wrong_sign_row a row whose multiplier has the wrong sign (else -1).
PolishOutcome solve_on_active_set(const JointProblem& p, const HorizonRows& rho_rows,
                                  const HorizonInputs& linear, const AlPoint& pt,
                                  const bool (&fixed)[kN], const bool (&dropped)[kStateRows],
                                  double tolerance, AlPoint& result, HorizonRows& y_out,
                                  int& blocking_input, double& blocking_value,
                                  int& wrong_sign_row) {
  blocking_input = -1;
  blocking_value = 0.0;
  wrong_sign_row = -1;
  const double a = p.input_limit;
  int free_index[kN], row_index[kStateRows];
  int n_free = 0, n_rows = 0;
  int first_free = kN;
  for (int k = 0; k < kN && first_free == kN; ++k)
    if (!fixed[k]) first_free = k;
  VelocityRuns runs;
  find_velocity_runs(pt, fixed, dropped, first_free, runs);
  for (int k = 0; k < kN; ++k)
    if (!fixed[k] && !runs.zero_input[k]) free_index[n_free++] = k;
  // Rows that depend on fixed inputs only (q_k, qd_k with u_0..u_{k-1} all at bounds) are met or
  // not by the bounds alone; they leave the equality system and get their multiplier afterwards.
  int pinned_index[kStateRows];
  int n_pinned = 0;
  for (int i = 0; i < kStateRows; ++i) {
    if (pt.excess(i) == 0.0 || dropped[i] || runs.eliminated_row[i]) continue;
    if (row_stage(i) < first_free)
      pinned_index[n_pinned++] = i;
    else
      row_index[n_rows++] = i;
  }
  if (n_rows > n_free) return PolishOutcome::kDependent;
  HorizonInputs u = pt.u;
  for (int r = 0; r < n_free; ++r) u(free_index[r]) = 0.0;
  for (int k = 0; k < kN; ++k)
    if (runs.zero_input[k]) u(k) = 0.0;
  HorizonRows rows0;  // rows with the free inputs at zero
  forced_rows(u, rows0);
  rows0 += p.free_response;
  const Eigen::Map<const Eigen::Matrix<double, kN, kN, Eigen::RowMajor>> hessian(gen::kHessian);
  const HorizonInputs hu = hessian * u;
  double rhs[kN];  // r = -(f + H u_fixed)_F: stationarity H_FF u_F - r + A' lambda = 0
  double h_ff[kN][kN];
  for (int r = 0; r < n_free; ++r) {
    rhs[r] = -(linear(free_index[r]) + hu(free_index[r]));
    for (int c = 0; c < n_free; ++c) h_ff[r][c] = gen::kHessian[free_index[r] * kN + free_index[c]];
  }
  double u_free[kN];
  double lambda[kN];
  if (n_rows == 0) {
    for (int r = 0; r < n_free; ++r) u_free[r] = rhs[r];
    if (!cholesky_solve(h_ff, n_free, u_free)) return PolishOutcome::kRejected;
  } else {
    // A' (n_free x n_rows), transposed in qr[][] (row c = active row c over the free inputs).
    double qr[kN][kN], reflector[kN][kN], r_factor[kN][kN], target[kN];
    for (int c = 0; c < n_rows; ++c) {
      const int i = row_index[c];
      target[c] = (pt.excess(i) > 0.0 ? p.row_limit(i) : -p.row_limit(i)) - rows0(i);
      for (int r = 0; r < n_free; ++r) qr[c][r] = row_entry(i, free_index[r]);
    }
    if (!householder_qr(qr, n_free, n_rows, reflector, r_factor)) return PolishOutcome::kDependent;
    double v[kN];  // u_F in Q coordinates: v = (y1, y2), R' y1 = target
    for (int c = 0; c < n_rows; ++c) {
      double t = target[c];
      for (int k = 0; k < c; ++k) t -= r_factor[k][c] * v[k];
      v[c] = t / r_factor[c][c];
    }
    const int n_null = n_free - n_rows;
    if (n_null < n_rows) {
      // Few free directions (e.g. cruising on the velocity limits): only the null-space basis
      // Z = Q[:, m:] is formed, O(n^2 (n - m)), instead of all of Q'H_FF Q, O(m n^2). Same system:
      //   Z'H_FF Z y2 = Z'(r - H_FF u_Y),  u_Y = Q (y1, 0);  R lambda = Q1'(r - H_FF u_F).
      // Storage: rows 0..n_null-1 of work[] hold Z' (one basis vector per row), rows
      // n_null..2 n_null-1 hold (H_FF Z)' (2 n_null < n_free <= N).
      double work[kN][kN];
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
      double residual[kN];  // r - H_FF u_Y
      double u_y[kN];
      for (int r = 0; r < n_free; ++r) u_y[r] = r < n_rows ? v[r] : 0.0;
      apply_reflectors(reflector, n_free, n_rows, u_y);
      for (int r = 0; r < n_free; ++r) {
        double t = rhs[r];
        for (int c = 0; c < n_free; ++c) t -= h_ff[r][c] * u_y[c];
        residual[r] = t;
      }
      if (n_null > 0) {
        double(&reduced)[kN][kN] =
            qr;  // A is no longer needed: reuse its storage (stack on the M7)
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
        if (!cholesky_solve(reduced, n_null, y2)) return PolishOutcome::kRejected;
        for (int b = 0; b < n_null; ++b) v[n_rows + b] = y2[b];
      }
      for (int r = 0; r < n_free; ++r) u_free[r] = v[r];
      apply_reflectors(reflector, n_free, n_rows, u_free);
      double q_residual[kN];  // Q'(r - H_FF u_F)
      for (int r = 0; r < n_free; ++r) {
        double t = rhs[r];
        for (int c = 0; c < n_free; ++c) t -= h_ff[r][c] * u_free[c];
        q_residual[r] = t;
      }
      apply_reflectors_transposed(reflector, n_free, n_rows, q_residual);
      for (int c = n_rows - 1; c >= 0; --c) {
        double t = q_residual[c];
        for (int k = c + 1; k < n_rows; ++k) t -= r_factor[c][k] * lambda[k];
        lambda[c] = t / r_factor[c][c];
      }
    } else {
      // Q' H_FF Q, one reflector P = I - 2 v v' at a time as the symmetric rank-2 update
      // P M P = M - h w' - w h',  p = M h,  w = 2 p - 2 (h'p) h  (h: reflector j),
      // on the lower triangle (rows >= j change, h is zero above j), mirrored at the end.
      double qhq[kN][kN];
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
      double q_rhs[kN];
      for (int r = 0; r < n_free; ++r) q_rhs[r] = rhs[r];
      apply_reflectors_transposed(reflector, n_free, n_rows, q_rhs);
      if (n_null > 0) {
        double(&reduced)[kN][kN] =
            qr;  // A is no longer needed: reuse its storage (stack on the M7)
        double y2[kN];
        for (int r = 0; r < n_null; ++r) {
          for (int c = 0; c <= r; ++c) reduced[r][c] = qhq[n_rows + r][n_rows + c];
          double t = q_rhs[n_rows + r];
          for (int c = 0; c < n_rows; ++c) t -= qhq[n_rows + r][c] * v[c];
          y2[r] = t;
        }
        if (!cholesky_solve(reduced, n_null, y2)) return PolishOutcome::kRejected;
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
    }
  }
  // A free input outside the box: the active set misses a bound. Report the first bound met on
  // the segment from pt.u (inside the box) to this solution, as a primal active-set step would.
  double t_block = INFINITY;
  for (int r = 0; r < n_free; ++r) {
    const int k = free_index[r];
    if (std::fabs(u_free[r]) <= a * (1.0 + 1e-12)) continue;  // round-off at a degenerate vertex
    const double bound = u_free[r] > 0.0 ? a : -a;
    const double t = (bound - pt.u(k)) / (u_free[r] - pt.u(k));
    if (t < t_block) {
      t_block = t;
      blocking_input = k;
      blocking_value = bound;
    }
  }
  if (blocking_input >= 0) return PolishOutcome::kRejected;
  for (int r = 0; r < n_free; ++r) u(free_index[r]) = clamp(u_free[r], -a, a);
  HorizonRows y = HorizonRows::Zero();
  for (int c = 0; c < n_rows; ++c) y(row_index[c]) = lambda[c];
  HorizonRows rows;
  HorizonInputs objective_g, lagrangian_gradient;
  objective_gradient(p, u, rows, objective_g);
  adjoint_rows(y, lagrangian_gradient);
  lagrangian_gradient += objective_g;
  recover_run_multipliers(runs, y, lagrangian_gradient);
  // Multiplier signs of the equality rows (and the eliminated run rows), in row order.
  for (int i = 0; i < kStateRows; ++i) {
    if (pt.excess(i) == 0.0 || dropped[i] || row_stage(i) < first_free) continue;
    if (y(i) * (pt.excess(i) > 0.0 ? 1.0 : -1.0) < 0.0) {  // wrong-sign multiplier
      wrong_sign_row = i;
      return PolishOutcome::kRejected;
    }
  }
  // KKT test: feasibility of all rows, sign of the reduced gradient on the fixed bounds.
  if (max_row_violation(rows, p.row_limit) > gen::kPrimalTolerance) return PolishOutcome::kRejected;
  // A pinned row's multiplier only enters the bound conditions of the fixed inputs it depends on
  // (the rows are at a degenerate vertex): each gives a half-line for it; take the feasible value
  // nearest zero. Pass 0 takes the rows in order, each against all its fixed inputs (exact for one
  // pinned row); pass 1 (several pinned rows) goes from the last stage down, each row against the
  // inputs no lower pinned row reaches, so that lower rows correct the earlier inputs (a triangular
  // choice). The projected-gradient test decides.
  const HorizonInputs base_gradient = lagrangian_gradient;
  const HorizonRows base_y = y;
  bool accepted = false;
  for (int pass = 0; pass < 2 && !accepted; ++pass) {
    if (pass == 1 && n_pinned < 2) break;
    lagrangian_gradient = base_gradient;
    y = base_y;
    bool consistent = true;
    for (int n = 0; n < n_pinned && consistent; ++n) {
      const int c = pass == 0 ? n : n_pinned - 1 - n;
      const int i = pinned_index[c];
      const int k_first = (pass == 1 && c > 0) ? row_stage(pinned_index[c - 1]) + 1 : 0;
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
      consistent = lo <= hi && (std::fabs(rows(i)) >= p.row_limit(i) - gen::kPrimalTolerance ||
                                (lo <= 0.0 && 0.0 <= hi));
      const double lambda_i = clamp(0.0, lo, hi);
      y(i) = lambda_i;
      for (int k = 0; k <= row_stage(i); ++k) lagrangian_gradient(k) += lambda_i * row_entry(i, k);
    }
    accepted = consistent && projected_gradient_norm(u, lagrangian_gradient, a) <= tolerance;
  }
  if (!accepted) return PolishOutcome::kRejected;
  evaluate(p, rho_rows, y, u, result);
  y_out = y;
  return PolishOutcome::kAccepted;
}

// Exact solve on the active set the augmented Lagrangian has identified: inputs at the box
// fixed, rows with a non-zero multiplier estimate as equalities.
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
    int blocking = -1, wrong_sign_row = -1;
    double blocking_value = 0.0;
    const PolishOutcome outcome =
        solve_on_active_set(p, rho_rows, linear, base, fixed, dropped, tolerance, result, y_out,
                            blocking, blocking_value, wrong_sign_row);
    if (outcome == PolishOutcome::kAccepted) return true;
    if (blocking >= 0) {
      fixed[blocking] = true;
      base.u(blocking) = blocking_value;
    } else if (wrong_sign_row >= 0 && drops < kMaxRowDrops) {
      dropped[wrong_sign_row] = true;
      ++drops;
    } else {
      return false;
    }
  }
  return false;
}

// x in joint j's terminal set X_f (README.md, "Terminal braking set").
bool in_terminal_set(int joint, double q, double qd) {
  const double q_max = gen::kPositionLimit_rad[joint];
  if (!(std::fabs(q) <= q_max && std::fabs(qd) <= gen::kVelocityLimit_rad_per_s[joint]))
    return false;
  for (int e = 0; e < kBrakingRows; ++e)
    if (!(std::fabs(q + gen::kBrakingLookahead_s[e] * qd) <=
          q_max + gen::kBrakingOffset_rad[joint * kBrakingRows + e]))
      return false;
  return true;
}

// The softening rule (README.md, "Status semantics"): the braking trajectory from x_0 - moving
// towards the nearer position limit, full braking, and once the velocity is small the position is
// held (u = -2 qd / Ts reverses it); moving away from it (or q = 0), braking without reversal
// (u = -qd / Ts, an exact stop once |qd| <= a Ts) - has the smallest excursion towards the limit
// approached and ends at rest when the horizon allows. Each row limit is widened to it: position
// rows to its largest |q| so far (its way back after the stop is not forced on the QP).
void widen_for_braking(double q0_rad, double qd0_rad_per_s, JointProblem& p) {
  const double q_max = p.row_limit(0), qd_max = p.row_limit(1);
  double q_brake = q0_rad, qd_brake = qd0_rad_per_s, q_excursion = 0.0;
  for (int k = 0; k < kN; ++k) {
    const bool towards_nearer_limit = qd_brake * q_brake > 0.0;
    const double u_brake =
        clamp((towards_nearer_limit ? -2.0 : -1.0) * qd_brake / kTs, -p.input_limit, p.input_limit);
    q_brake += kTs * qd_brake + kHalfTs2 * u_brake;
    qd_brake += kTs * u_brake;
    q_excursion = max_of(q_excursion, std::fabs(q_brake));
    p.row_limit(2 * k) = max_of(q_max, q_excursion);
    p.row_limit(2 * k + 1) = max_of(qd_max, std::fabs(qd_brake));
    p.softened = p.softened || std::fabs(q_brake) > q_max + gen::kPrimalTolerance ||
                 std::fabs(qd_brake) > qd_max + gen::kPrimalTolerance;
  }
  for (int e = 0; e < kBrakingRows; ++e) {
    const int i = kStageRows + e;
    const double limit = p.row_limit(i);
    const double b_brake = std::fabs(q_brake + gen::kBrakingLookahead_s[e] * qd_brake);
    p.row_limit(i) = max_of(limit, b_brake);
    p.softened = p.softened || b_brake > limit + gen::kPrimalTolerance;
  }
}

}  // namespace

JointProblem build_joint_problem(int joint, double q0_rad, double qd0_rad_per_s,
                                 const HorizonPoints& q_ref, const HorizonPoints& qd_ref,
                                 const HorizonInputs& u_ref) {
  JointProblem p;
  const double q_max = gen::kPositionLimit_rad[joint];
  const double qd_max = gen::kVelocityLimit_rad_per_s[joint];
  p.input_limit = gen::kAccelerationLimit_rad_per_s2[joint];
  p.input_reference = u_ref;
  const double eq0 = q0_rad - q_ref(0), eqd0 = qd0_rad_per_s - qd_ref(0);
  p.constant = gen::kStageWeightQ * eq0 * eq0 + gen::kStageWeightQd * eqd0 * eqd0;
  for (int k = 0; k < kN; ++k) {
    p.free_response(2 * k) = q0_rad + (k + 1) * kTs * qd0_rad_per_s;
    p.free_response(2 * k + 1) = qd0_rad_per_s;
    p.reference(2 * k) = q_ref(k + 1);
    p.reference(2 * k + 1) = qd_ref(k + 1);
    p.row_weight(2 * k) = gen::kWeightQ[k];
    p.row_weight(2 * k + 1) = gen::kWeightQd[k];
    p.row_limit(2 * k) = q_max;
    p.row_limit(2 * k + 1) = qd_max;
  }
  // Terminal braking rows b_e = q_N + c_e qd_N: no cost, limit q_max + d_e.
  for (int e = 0; e < kBrakingRows; ++e) {
    const int i = kStageRows + e;
    const double c = gen::kBrakingLookahead_s[e];
    p.free_response(i) = p.free_response(kStageRows - 2) + c * p.free_response(kStageRows - 1);
    p.reference(i) = 0.0;
    p.row_weight(i) = 0.0;
    p.row_limit(i) = q_max + gen::kBrakingOffset_rad[joint * kBrakingRows + e];
  }
  // From a state in X_f the braking trajectory stays within every limit (README.md, "Status
  // semantics"): nothing to widen, the simulation is skipped.
  if (!in_terminal_set(joint, q0_rad, qd0_rad_per_s)) widen_for_braking(q0_rad, qd0_rad_per_s, p);
  return p;
}

double joint_objective(const JointProblem& p, const HorizonInputs& u) {
  HorizonRows rows;
  forced_rows(u, rows);
  rows += p.free_response;
  return detail::objective_value(p, u, rows);
}

void solve_joint(const JointProblem& p, const JointWarmStart& warm, JointSolution& out) {
  const double a = p.input_limit;
  AlPoint pt, trial;
  HorizonRows y = HorizonRows::Zero();
  // Penalties start at the generated values and grow where the outer loop stalls (below).
  HorizonRows rho_rows = Eigen::Map<const HorizonRows>(gen::kPenalty);
  // Gradient of V at U = 0 is the QP's linear term f; it scales the stationarity tolerance.
  HorizonInputs linear;  // f of 0.5 U'HU + f'U
  detail::linear_term(p, linear);
  const double tolerance =
      gen::kStationarityTolerance * std::fmax(1.0, linear.cwiseAbs().maxCoeff());
  const Eigen::Map<const Eigen::Matrix<double, kN, kN, Eigen::RowMajor>> h_inverse(
      gen::kHessianInverse);
  const HorizonInputs unconstrained = -(h_inverse * linear);
  out.newton_iterations = 0;
  out.outer_iterations = 0;

  // 1. The unconstrained optimum, if it meets every limit, is the exact solution. One evaluation
  // of its rows and grad V serves the limit check, the stationarity residual, V(U) and the
  // certificate (the same numbers the separate calls computed, bit for bit).
  if (unconstrained.cwiseAbs().maxCoeff() <= a) {
    HorizonRows rows;
    HorizonInputs gradient;
    objective_gradient(p, unconstrained, rows, gradient);
    if (max_row_violation(rows, p.row_limit) <= 0.0) {
      out.inputs = unconstrained;
      out.multipliers.setZero();
      out.primal_residual = 0.0;
      out.stationarity_residual = projected_gradient_norm(unconstrained, gradient, a) / tolerance *
                                  gen::kStationarityTolerance;
      out.objective = detail::objective_value(p, unconstrained, rows);
      const QpCertificate certificate =
          certify_evaluated(p, out.inputs, out.multipliers, rows, gradient);
      out.suboptimality_bound = certificate.suboptimality_bound;
      if (certificate_accepts(certificate, out.objective)) {
        out.status = p.softened ? SolveStatus::kStateConstraintsSoftened : SolveStatus::kConverged;
        return;
      }
    }
  }

  // 2. Augmented Lagrangian on the state rows, projected Newton on the input box.
  if (warm.valid) y = warm.multipliers;
  evaluate(p, rho_rows, y, project_box(unconstrained, a), pt);
  if (warm.valid) {
    evaluate(p, rho_rows, y, project_box(warm.inputs, a), trial);
    if (trial.value < pt.value) pt = trial;
  }
  bool converged = false;
  double primal = 0.0, stationarity = 0.0;
  double previous_primal = INFINITY, rho_growth = 1.0;
  constexpr double kMaxPenaltyGrowth = 1e6;
  for (int outer = 0; outer < gen::kMaxOuterIterations && !converged; ++outer) {
    bool inner_done = false;
    // The full projected step is accepted with a rounding slack, so at the rounding floor two
    // iterates can alternate without progress: a few steps without a new best value end the
    // inner loop and hand over to the multiplier update and the exact polish.
    double best_value = pt.value;
    int stalled_steps = 0;
    while (out.newton_iterations < gen::kMaxNewtonIterations) {
      stationarity = projected_gradient_norm(pt.u, pt.gradient, a);
      if (stationarity <= tolerance) {
        inner_done = true;
        break;
      }
      ++out.newton_iterations;
      if (!projected_newton_step(p, rho_rows, y, pt, trial)) break;
      if (pt.value < best_value) {
        best_value = pt.value;
        stalled_steps = 0;
      } else if (++stalled_steps >= kMaxStalledSteps) {
        break;
      }
    }
    // Residual of primal feasibility and complementarity together: s - Pi(s + y/rho) = 0 iff
    // s is feasible and y is a valid multiplier for it (y != 0 only on a row at its limit).
    const HorizonRows y_old = y;
    primal = 0.0;
    for (int i = 0; i < kStateRows; ++i) {
      const double z = pt.rows(i) + y_old(i) / rho_rows(i);
      primal = max_of(primal, std::fabs(pt.rows(i) - clamp(z, -p.row_limit(i), p.row_limit(i))));
    }
    // Multiplier update y <- rho (z - Pi(z)); the gradient at pt is then the Lagrangian's.
    y = (pt.excess.array() * rho_rows.array()).matrix();
    ++out.outer_iterations;
    converged = inner_done && primal <= gen::kPrimalTolerance;
    if (!converged && polish_active_set(p, rho_rows, linear, pt, tolerance, trial, y)) {
      pt = trial;
      primal = std::fmax(0.0, max_row_violation(pt.rows, p.row_limit));
      stationarity = 0.0;
      converged = true;
    }
    if (!converged && out.newton_iterations >= gen::kMaxNewtonIterations) break;
    // A row whose multiplier must balance a much larger cost gradient (e.g. the velocity limit
    // against the 1e6 position weight when the target is far) gains only rho * excess per update:
    // when the residual did not shrink by 4, raise the penalties tenfold (bounded).
    if (!converged && primal > 0.25 * previous_primal && rho_growth < kMaxPenaltyGrowth) {
      rho_rows *= 10.0;
      rho_growth *= 10.0;
    }
    previous_primal = primal;
    if (!converged) evaluate(p, rho_rows, y, pt.u, pt);
  }
  out.inputs = pt.u;
  out.multipliers = y;
  out.primal_residual = primal;
  out.stationarity_residual = stationarity / tolerance * gen::kStationarityTolerance;
  // Every returned solution carries its duality-gap certificate; "converged" requires it. One
  // evaluation of the rows and grad V at U gives V(U) and the certificate.
  HorizonRows final_rows;
  HorizonInputs final_gradient;
  objective_gradient(p, out.inputs, final_rows, final_gradient);
  out.objective = detail::objective_value(p, out.inputs, final_rows);
  const QpCertificate certificate =
      certify_evaluated(p, out.inputs, out.multipliers, final_rows, final_gradient);
  out.suboptimality_bound = certificate.suboptimality_bound;
  converged = converged && certificate_accepts(certificate, out.objective);
  if (!converged)
    out.status = SolveStatus::kIterationCap;
  else
    out.status = p.softened ? SolveStatus::kStateConstraintsSoftened : SolveStatus::kConverged;
}

void shift_into_warm_start(const JointSolution& s, JointWarmStart& warm) {
  warm.inputs.head(kN - 1) = s.inputs.tail(kN - 1);
  warm.inputs(kN - 1) = s.inputs(kN - 1);
  // Stage rows move one stage ahead (the last stage's repeated); the braking rows stay at N.
  warm.multipliers.head(kStageRows - 2) = s.multipliers.segment(2, kStageRows - 2);
  warm.multipliers.segment(kStageRows - 2, 2) = s.multipliers.segment(kStageRows - 2, 2);
  warm.multipliers.tail(kBrakingRows) = s.multipliers.tail(kBrakingRows);
  warm.valid = s.status != SolveStatus::kInvalidInput;
}

}  // namespace needle::mpc
