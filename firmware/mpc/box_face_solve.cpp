#include "firmware/mpc/box_face_solve.hpp"

#include <cstdint>

#include "firmware/mpc/face_riccati.hpp"
#include "firmware/mpc/horizon_model.hpp"
#include "firmware/mpc/qp_certificate.hpp"

namespace needle::mpc::detail {
namespace {

constexpr double kHalfTs2 = 0.5 * kTs * kTs;
constexpr RowPenalties kNoPenalties{};  // the rows are not in the objective of this method

// The state rows the face holds on one limit (side +1: upper): none; a prefix, the position rows
// q_1..q_{last+1}, which fix u_0..u_last; or a run, the velocity rows qd_{first+1}..qd_{last+1},
// held as the row qd_{first+1} with u_{first+1}..u_last fixed at 0 (qd_{m+1} = qd_m + Ts u_m:
// the same set). Stages k name the rows q_{k+1} (row 2k) and qd_{k+1} (row 2k + 1).
enum class Held : std::uint8_t { kNone, kPositionPrefix, kVelocityRun };
struct HeldRows {
  Held kind = Held::kNone;
  int first = 0, last = -1;
  double side = 0.0;
  // A run whose held row no free input moves (u_0..u_first all on a bound): u_first leaves its
  // bound and the row fixes it, u_first = (side m - qd_0) / Ts - sum_{k<first} u_k.
  bool pinned = false;
};

int held_row(const HeldRows& held, int stage) {
  return held.kind == Held::kPositionPrefix ? 2 * stage : 2 * stage + 1;
}

// The inputs the held rows fix.
bool determined(const HeldRows& held, int k) {
  if (held.kind == Held::kPositionPrefix) return k <= held.last;
  if (held.kind == Held::kVelocityRun)
    return (k > held.first && k <= held.last) || (held.pinned && k == held.first);
  return false;
}

// A run is pinned when the inputs before its held row are all on a bound and the row's own input
// is on one too (or already fixed by it); its input then leaves the bound. True if it became so.
bool update_pinned(HeldRows& held, bool (&at_bound)[kN]) {
  const bool was = held.pinned;
  held.pinned = held.kind == Held::kVelocityRun && (was || at_bound[held.first]);
  for (int k = 0; held.pinned && k < held.first; ++k) held.pinned = at_bound[k];
  if (held.pinned) at_bound[held.first] = false;
  return held.pinned && !was;
}

// The warm start's held rows, from its non-zero multipliers: none, a prefix or a run. False for
// any other pattern (left to the augmented Lagrangian).
bool warm_held_rows(const JointWarmStart& warm, HeldRows& held) {
  held = HeldRows{};
  for (int i = 0; i < kStateRows; ++i) {
    const double y = warm.multipliers(i);
    if (y == 0.0) continue;
    if (i >= kStageRows) return false;  // a braking row
    const Held kind = i % 2 == 0 ? Held::kPositionPrefix : Held::kVelocityRun;
    const double side = y > 0.0 ? 1.0 : -1.0;
    const int stage = i / 2;
    if (held.kind == Held::kNone && (kind == Held::kVelocityRun || stage == 0)) {
      held = HeldRows{kind, stage, stage, side};
      continue;
    }
    if (kind != held.kind || side != held.side || stage != held.last + 1) return false;
    held.last = stage;
  }
  // The shift repeats the last stage's multipliers, a guess for the stage it adds: that row starts
  // free and joins if the face's minimiser leaves it (a joint oscillating on its limit holds it in
  // every other cycle).
  if (held.kind != Held::kNone && held.last == kN - 1 && --held.last < held.first)
    held = HeldRows{};
  return true;
}

// Sets the inputs the held rows fix: a prefix's from q_{k+1} = side m (in forced_rows'
// arithmetic, so the rows meet their limits to rounding), a run's at 0. False if one leaves the
// box.
bool apply_held_rows(const JointProblem& p, const HeldRows& held, HorizonInputs& u) {
  if (held.kind == Held::kVelocityRun) {
    for (int k = held.first + 1; k <= held.last; ++k) u(k) = 0.0;
    if (!held.pinned) return true;
    const int i = 2 * held.first + 1;
    double before = 0.0;
    for (int k = 0; k < held.first; ++k) before += u(k);
    u(held.first) = (held.side * p.row_limit(i) - p.free_response(i)) / kTs - before;
    return std::fabs(u(held.first)) <= p.input_limit;
  }
  double q = 0.0, qd = 0.0;  // the inputs' part of the state
  for (int k = 0; held.kind == Held::kPositionPrefix && k <= held.last; ++k) {
    const double target = held.side * p.row_limit(2 * k) - p.free_response(2 * k);
    const double uk = (target - q - kTs * qd) / kHalfTs2;
    if (!(std::fabs(uk) <= p.input_limit)) return false;
    u(k) = uk;
    q += kTs * qd + kHalfTs2 * uk;
    qd += kTs * uk;
  }
  return true;
}

// The step d from u to the face's minimiser: the Riccati solve on the free inputs, and for a run
// its held row qd_{first+1} = side m by one more: d = d0 + lambda w, d0 = -H_FF^-1 g_F,
// w = -H_FF^-1 a (a: the row over the inputs, Ts on u_0..u_first), lambda from the row's equation
// (its Schur complement a'H_FF^-1 a is 1 x 1). False if a pivot is not positive.
bool face_step(const JointProblem& p, const HeldRows& held, const bool (&fixed)[kN],
               const HorizonRows& rows_u, const HorizonInputs& g, HorizonInputs& d,
               double& lambda) {
  FaceFactor factor;
  if (!factor_and_solve_face(kNoPenalties, fixed, g, d, factor)) return false;
  lambda = 0.0;
  if (held.kind != Held::kVelocityRun || held.pinned) return true;
  const int i = held_row(held, held.first);
  HorizonInputs a = HorizonInputs::Zero(), w;
  for (int k = 0; k <= held.first; ++k) a(k) = kTs;
  solve_face(factor, a, w);
  const double schur = -a.dot(w);  // a'H_FF^-1 a
  if (!(schur > 0.0)) return false;
  lambda = (rows_u(i) + a.dot(d) - held.side * p.row_limit(i)) / schur;
  d += lambda * w;
  return true;
}

// The held rows' multipliers from the stationarity of the inputs they fix (g: grad V at u).
// Prefix: g_k + sum_{i=k}^{K-1} y_i Ts^2 (i - k + 1/2) = 0, from k = K - 1 down with the running
// sums L = sum_{i>k} y_i and M = sum_{i>k} (i - k - 1) y_i. Run: u_m (first < m <= last) moves the
// rows qd_{j+1}, j >= m, by Ts, so g_m + Ts sum_{j>=m} y_j = 0; the held row takes the rest of
// lambda, which the inputs up to `first` see (Ts sum_{j>=first} y_j = Ts lambda).
void held_multipliers(const HeldRows& held, const HorizonInputs& g, double lambda, HorizonRows& y) {
  y.setZero();
  if (held.kind == Held::kPositionPrefix) {
    double sum = 0.0, moment = 0.0;
    for (int k = held.last; k >= 0; --k) {
      const double y_k = 2.0 * (-g(k) / (kTs * kTs) - moment - 1.5 * sum);
      moment += sum;
      sum += y_k;
      y(2 * k) = y_k;
    }
  } else if (held.kind == Held::kVelocityRun) {
    double later = 0.0;  // sum of y_j over j > m
    for (int m = held.last; m > held.first; --m) {
      const double from_m = -g(m) / kTs;
      y(2 * m + 1) = from_m - later;
      later = from_m;
    }
    // A pinned run's held row: from the stationarity of u_first, g_first + Ts sum_{j>=first} y_j =
    // 0.
    const double from_first = held.pinned ? -g(held.first) / kTs : lambda;
    y(2 * held.first + 1) = from_first - later;
  }
}

// The first free input that the segment u -> u + d takes past its bound: true with t in [0, 1)
// and the input, false if u + d stays in the box.
bool first_blocking_bound(const HorizonInputs& u, const HorizonInputs& d, const bool (&fixed)[kN],
                          double a, double& t_block, int& blocking) {
  t_block = 1.0;
  blocking = -1;
  for (int k = 0; k < kN; ++k) {
    if (fixed[k] || !(std::fabs(u(k) + d(k)) > a)) continue;
    const double t = ((d(k) > 0.0 ? a : -a) - u(k)) / d(k);
    if (t < t_block) {
      t_block = t;
      blocking = k;
    }
  }
  return blocking >= 0;
}

// The input on a bound whose (Lagrangian) gradient points most into the box beyond the tolerance
// (at the upper bound g_k <= 0 is optimal, at the lower g_k >= 0), or -1.
int most_inward_fixed_input(const HorizonInputs& u, const HorizonInputs& g,
                            const bool (&at_bound)[kN], double tolerance) {
  int worst = -1;
  double worst_g = tolerance;
  for (int k = 0; k < kN; ++k) {
    if (!at_bound[k]) continue;
    const double inward = u(k) > 0.0 ? g(k) : -g(k);
    if (inward > worst_g) {
      worst_g = inward;
      worst = k;
    }
  }
  return worst;
}

enum class RowCheck : std::uint8_t { kHold, kHeldRowsGrow, kLeft };

// True if row i is beyond its limit (by more than the primal tolerance) on `side` (0: either).
bool beyond(const JointProblem& p, const HorizonRows& rows, int i, double side) {
  return std::fabs(rows(i)) > p.row_limit(i) + gen::kPrimalTolerance &&
         (side == 0.0 || (rows(i) > 0.0) == (side > 0.0));
}

// After a face step: every row within its limit; or a row beyond it next to the held rows joins
// them (the prefix's next position row, a velocity row at either end of the run; with none held,
// the first row beyond starts a prefix if it is q_1, a run if it is a velocity row). Rows after it
// may be beyond theirs too: the joined row's input moves them. Any other row beyond: kLeft.
RowCheck check_rows(const JointProblem& p, const HorizonRows& rows, HeldRows& held) {
  int first_beyond = 0;
  while (first_beyond < kStateRows && !beyond(p, rows, first_beyond, 0.0)) ++first_beyond;
  if (first_beyond == kStateRows) return RowCheck::kHold;
  if (held.kind == Held::kNone) {
    const bool q1 = first_beyond == 0, velocity = first_beyond < kStageRows && first_beyond % 2;
    if (!q1 && !velocity) return RowCheck::kLeft;
    const int stage = first_beyond / 2;
    held = HeldRows{q1 ? Held::kPositionPrefix : Held::kVelocityRun, stage, stage,
                    rows(first_beyond) > 0.0 ? 1.0 : -1.0};
    return RowCheck::kHeldRowsGrow;
  }
  if (held.last + 1 < kN && beyond(p, rows, held_row(held, held.last + 1), held.side)) {
    ++held.last;
    return RowCheck::kHeldRowsGrow;
  }
  if (held.kind == Held::kVelocityRun && held.first > 0 &&
      beyond(p, rows, held_row(held, held.first - 1), held.side)) {
    --held.first;
    held.pinned = false;  // update_pinned decides again
    return RowCheck::kHeldRowsGrow;
  }
  return RowCheck::kLeft;
}

enum class SignCheck : std::uint8_t { kRight, kDropped, kStuck };

// Dual step on the held rows: an end row with a wrong-signed multiplier leaves (a prefix's last, a
// run's last or first); a wrong sign inside them: kStuck (left to the augmented Lagrangian).
SignCheck drop_wrong_sign(const HorizonRows& y, HeldRows& held) {
  if (held.kind == Held::kNone) return SignCheck::kRight;
  auto wrong = [&](int stage) { return held.side * y(held_row(held, stage)) < 0.0; };
  if (wrong(held.last)) {
    --held.last;
  } else if (held.kind == Held::kVelocityRun && wrong(held.first)) {
    ++held.first;  // a pinned run's input u_first is free again
    held.pinned = false;
  } else {
    for (int stage = held.first; stage <= held.last; ++stage)
      if (wrong(stage)) return SignCheck::kStuck;
    return SignCheck::kRight;
  }
  if (held.last < held.first) held = HeldRows{};
  return SignCheck::kDropped;
}

}  // namespace

bool accept_face_point(const JointProblem& p, const HorizonInputs& u, const HorizonRows& y,
                       const HorizonRows& rows, const HorizonInputs& gradient,
                       const HorizonInputs& lagrangian_gradient, double tolerance,
                       JointSolution& out) {
  const QpCertificate certificate = certify_evaluated(p, u, y, rows, gradient);
  const double objective = objective_value(p, u, rows);
  if (!certificate_accepts(certificate, objective)) return false;
  out.inputs = u;
  out.multipliers = y;
  out.objective = objective;
  out.primal_residual = std::fmax(0.0, certificate.max_row_violation);
  out.stationarity_residual = projected_gradient_norm(u, lagrangian_gradient, p.input_limit) /
                              tolerance * gen::kStationarityTolerance;
  out.suboptimality_bound = certificate.suboptimality_bound;
  out.status = p.softened ? SolveStatus::kStateConstraintsSoftened : SolveStatus::kConverged;
  return true;
}

bool solve_on_box_faces(const JointProblem& p, const JointWarmStart& warm, double tolerance,
                        JointSolution& out) {
  const double a = p.input_limit;
  HeldRows held;
  if (!warm_held_rows(warm, held)) return false;
  HorizonInputs u = project_box(warm.inputs, a);
  if (!apply_held_rows(p, held, u)) return false;
  bool at_bound[kN], fixed[kN];
  for (int k = 0; k < kN; ++k) at_bound[k] = !determined(held, k) && std::fabs(u(k)) >= a;
  HorizonRows rows, y;
  HorizonInputs g, d, lagrangian_gradient;
  objective_gradient(p, u, rows, g);
  for (int change = 0; change <= kMaxFaceChanges; ++change) {
    if (update_pinned(held, at_bound)) {
      if (!apply_held_rows(p, held, u)) return false;
      objective_gradient(p, u, rows, g);
    }
    for (int k = 0; k < kN; ++k) fixed[k] = at_bound[k] || determined(held, k);
    double lambda = 0.0;
    if (!face_step(p, held, fixed, rows, g, d, lambda)) return false;
    double t = 1.0;
    int blocking = -1;
    if (first_blocking_bound(u, d, fixed, a, t, blocking)) {  // primal step: fix it and go on
      u += t * d;
      u(blocking) = d(blocking) > 0.0 ? a : -a;
      at_bound[blocking] = true;
      u = project_box(u, a);  // rounding of the step
      objective_gradient(p, u, rows, g);
      continue;
    }
    u += d;
    objective_gradient(p, u, rows, g);
    const RowCheck row_check = check_rows(p, rows, held);
    if (row_check == RowCheck::kLeft) return false;
    if (row_check == RowCheck::kHeldRowsGrow) {  // primal step: the row joins, its input follows
      for (int k = 0; k < kN; ++k) at_bound[k] = at_bound[k] && !determined(held, k);
      if (!apply_held_rows(p, held, u)) return false;
      objective_gradient(p, u, rows, g);
      continue;
    }
    held_multipliers(held, g, lambda, y);
    lagrangian_gradient = g;
    if (held.kind != Held::kNone) {
      HorizonInputs row_part;
      adjoint_rows(y, row_part);
      lagrangian_gradient += row_part;
    }
    const int released = most_inward_fixed_input(u, lagrangian_gradient, at_bound, tolerance);
    if (released >= 0) {  // dual step
      at_bound[released] = false;
      continue;
    }
    const SignCheck sign_check = drop_wrong_sign(y, held);  // dual step on the rows
    if (sign_check == SignCheck::kStuck) return false;
    if (sign_check == SignCheck::kDropped) continue;
    return accept_face_point(p, u, y, rows, g, lagrangian_gradient, tolerance, out);
  }
  return false;
}

}  // namespace needle::mpc::detail
