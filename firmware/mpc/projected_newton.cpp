#include "firmware/mpc/projected_newton.hpp"

#include <cmath>

#include "firmware/mpc/face_riccati.hpp"
#include "firmware/mpc/horizon_model.hpp"

namespace needle::mpc::detail {
namespace {

constexpr double kArmijo = 1e-4;
constexpr double kKinkBand = 1e-9;

// Minimiser of phi(U + t d) over t in [0, t_max] (see projected_newton_step): the zero of the
// piecewise-linear, non-decreasing slope, or t_max when the slope stays negative. The slope at a
// point is evaluated directly (not accumulated along the walk): phi'(t) = slope0 + t curvature_v
// + sum_i rho_i (excess_i(t) - excess_i(0)) sd_i.
double exact_ray_minimiser(const JointProblem& p, const HorizonRows& rho_rows,
                           const HorizonRows& y_over_rho, const AlPoint& pt, const HorizonRows& sd,
                           double slope0, double curvature_v, double t_max) {
  double breakpoint[2 * kStateRows + 1];  // two per row and t_max
  int n_break = 0;
  for (int i = 0; i < kStateRows; ++i) {
    if (sd(i) == 0.0) continue;
    const double z = pt.rows(i) + y_over_rho(i);
    const double m = p.row_limit(i);
    const double inverse_sd = 1.0 / sd(i);  // one divide per row, not two
    const double t_low = (-m - z) * inverse_sd, t_high = (m - z) * inverse_sd;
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
      const double z = pt.rows(i) + y_over_rho(i) + t * sd(i);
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

// Bounds that are (almost) active with the gradient pushing outwards stay fixed.
void fix_outward_bounds(const AlPoint& pt, double a, bool (&fixed)[kN]) {
  double width = 0.0;
  for (int k = 0; k < kN; ++k)
    width = max_of(
        width,
        std::fabs(pt.u(k) - clamp(pt.u(k) - pt.gradient(k) / gen::kHessianLipschitz, -a, a)));
  const double epsilon = std::fmin(0.01 * a, width);
  for (int k = 0; k < kN; ++k)
    fixed[k] = (pt.u(k) >= a - epsilon && pt.gradient(k) < 0.0) ||
               (pt.u(k) <= -a + epsilon && pt.gradient(k) > 0.0);
}

// The penalties of the rows the current piece penalises (face_riccati.hpp). Rows on (or within
// round-off of) their kink count as penalised: the exact ray search lands iterates on kinks, and
// leaving such a row out made the next Newton step overshoot it and stall at a zero step.
// Returns the number of rows penalised only for lying on their kink (excess 0).
int penalised_rows(const JointProblem& p, const HorizonRows& rho_rows,
                   const HorizonRows& y_over_rho, const AlPoint& pt, RowPenalties& penalties) {
  int on_kink = 0;
  auto penalty = [&](int i) {
    const double rho = rho_rows(i);
    if (pt.excess(i) != 0.0) return rho;
    const double z = pt.rows(i) + y_over_rho(i);
    if (std::fabs(z) < p.row_limit(i) * (1.0 - kKinkBand)) return 0.0;
    ++on_kink;
    return rho;
  };
  for (int k = 0; k < kN; ++k) {
    penalties.q[k] = penalty(2 * k);
    penalties.qd[k] = penalty(2 * k + 1);
  }
  for (int e = 0; e < kBrakingRows; ++e) penalties.braking[e] = penalty(kStageRows + e);
  return on_kink;
}

// Rows on their kink enter the Newton Hessian (penalised_rows); one that the direction moves
// inwards, where it is not penalised, leaves it (true if any did; the direction is then made
// again). Kept in, such a row held the step to ~1e-7 of the value per Newton step when a
// joint's reference sat on its position limit, and the inner loop crawled to the Newton cap.
bool release_inward_kink_rows(const HorizonRows& y_over_rho, const AlPoint& pt,
                              const HorizonInputs& direction, RowPenalties& penalties) {
  HorizonRows sd;
  forced_rows(direction, sd);
  bool released = false;
  auto release = [&](int i, double& penalty) {
    if (penalty == 0.0 || pt.excess(i) != 0.0) return;  // unpenalised, or off its kink
    const double z = pt.rows(i) + y_over_rho(i);
    if ((z > 0.0 && sd(i) < 0.0) || (z < 0.0 && sd(i) > 0.0)) {
      penalty = 0.0;
      released = true;
    }
  };
  for (int k = 0; k < kN; ++k) {
    release(2 * k, penalties.q[k]);
    release(2 * k + 1, penalties.qd[k]);
  }
  for (int e = 0; e < kBrakingRows; ++e) release(kStageRows + e, penalties.braking[e]);
  return released;
}

// The full projected step (with the fixed inputs pushed along -g) changes many bounds at once;
// it is kept (pt <- trial, true) if it decreases phi enough (Armijo along the projection arc).
bool accept_full_projected_step(const JointProblem& p, const HorizonRows& rho_rows,
                                const HorizonRows& y_over_rho, const HorizonInputs& direction,
                                const bool (&fixed)[kN], AlPoint& pt, AlPoint& trial) {
  HorizonInputs full = direction;
  for (int k = 0; k < kN; ++k)
    if (fixed[k]) full(k) = -pt.gradient(k) / gen::kHessianLipschitz;
  evaluate(p, rho_rows, y_over_rho, project_box(pt.u + full, p.input_limit), trial);
  const double slack = 1e-14 * (std::fabs(pt.value) + 1.0);
  if (trial.value <= pt.value + kArmijo * pt.gradient.dot(trial.u - pt.u) + slack) {
    pt = trial;
    return true;
  }
  return false;
}

// Largest t <= 1 keeping u + t d in the box; inputs on their bound with d pointing outwards are
// fixed (they block the ray). True if any input was fixed.
bool ray_length_in_box(const HorizonInputs& u, const HorizonInputs& direction, double a,
                       bool (&fixed)[kN], double& t_max) {
  t_max = 1.0;
  bool blocked = false;
  for (int k = 0; k < kN; ++k) {
    double tk = 1.0;
    if (direction(k) > 0.0) tk = (a - u(k)) / direction(k);
    if (direction(k) < 0.0) tk = (-a - u(k)) / direction(k);
    if (tk <= 1e-14) {
      fixed[k] = true;
      blocked = true;
    }
    t_max = std::fmin(t_max, tk);
  }
  return blocked;
}

// Exact minimiser along the ray inside the box: phi is a convex piecewise quadratic along it,
// so its monotone derivative is searched (exact_ray_minimiser). pt <- the point found if it
// strictly decreases phi.
bool exact_ray_step(const JointProblem& p, const HorizonRows& rho_rows,
                    const HorizonRows& y_over_rho, const HorizonInputs& direction, double t_max,
                    AlPoint& pt, AlPoint& trial) {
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
  double lo = exact_ray_minimiser(p, rho_rows, y_over_rho, pt, sd, slope0, curvature_v, t_max);
  if (!(lo > 0.0)) return false;
  evaluate(p, rho_rows, y_over_rho, project_box(pt.u + lo * direction, p.input_limit), trial);
  // A step without strict decrease is a stall: hand over to the multiplier update and the polish.
  if (!(trial.value < pt.value - 1e-15 * std::fabs(pt.value))) return false;
  pt = trial;
  return true;
}

}  // namespace

bool projected_newton_step(const JointProblem& p, const HorizonRows& rho_rows,
                           const HorizonRows& y_over_rho, AlPoint& pt, AlPoint& trial) {
  const double a = p.input_limit;
  bool fixed[kN];
  fix_outward_bounds(pt, a, fixed);
  RowPenalties penalties;
  const int on_kink = penalised_rows(p, rho_rows, y_over_rho, pt, penalties);
  HorizonInputs direction;
  double t_max = 1.0;
  // A free input sitting on its bound whose Newton step points outwards blocks the ray: fix it
  // and recompute (at most N times). Before, rows on their kink that the step moves inwards are
  // released (at most as many passes as there are such rows).
  int releases = 0, blocked = 0;
  while (true) {
    if (!face_newton_direction(penalties, fixed, pt.gradient, direction)) return false;
    if (blocked == 0 && releases < on_kink &&
        release_inward_kink_rows(y_over_rho, pt, direction, penalties)) {
      ++releases;
      continue;
    }
    if (blocked == 0 &&
        accept_full_projected_step(p, rho_rows, y_over_rho, direction, fixed, pt, trial))
      return true;
    if (!ray_length_in_box(pt.u, direction, a, fixed, t_max) || ++blocked > kN) break;
  }
  if (!(t_max > 0.0)) return false;
  return exact_ray_step(p, rho_rows, y_over_rho, direction, t_max, pt, trial);
}

}  // namespace needle::mpc::detail
