#include "firmware/mpc/qp_certificate.hpp"

#include <cmath>

#include "firmware/mpc/horizon_model.hpp"

namespace needle::mpc {

namespace {
// max for non-NaN accumulators, as std::fmax (a NaN v is ignored) but inlined: libm's fmax was a
// call per row and input.
double max_of(double acc, double v) { return v > acc ? v : acc; }
}  // namespace

QpCertificate certify_solution(const JointProblem& p, const HorizonInputs& u,
                               const HorizonRows& y) {
  HorizonRows rows;
  HorizonInputs g;
  detail::objective_gradient(p, u, rows, g);
  return certify_evaluated(p, u, y, rows, g);
}

QpCertificate certify_evaluated(const JointProblem& p, const HorizonInputs& u, const HorizonRows& y,
                                const HorizonRows& rows, const HorizonInputs& objective_gradient) {
  QpCertificate c;
  HorizonInputs g = objective_gradient;
  bool y_zero = true;
  for (int i = 0; i < kStateRows; ++i) y_zero = y_zero && y(i) == 0.0;
  if (!y_zero) {
    HorizonInputs row_part;
    detail::adjoint_rows(y, row_part);
    g += row_part;
  }
  const double mu = generated::kHessianStrongConvexity;
  const double a = p.input_limit;
  // Sums of |terms| that scale the rounding allowance: of the complementarity and the box part.
  double gap = 0.0, row_magnitude = 0.0, box_magnitude = 0.0;
  c.max_row_violation = -INFINITY;
  if (y_zero) {  // the complementarity terms are exactly zero
    for (int i = 0; i < kStateRows; ++i)
      c.max_row_violation = max_of(c.max_row_violation, std::fabs(rows(i)) - p.row_limit(i));
  } else {
    for (int i = 0; i < kStateRows; ++i) {
      gap +=
          std::fabs(y(i)) * p.row_limit(i) - y(i) * rows(i);  // complementarity, >= 0 if feasible
      row_magnitude += std::fabs(y(i)) * (p.row_limit(i) + std::fabs(rows(i)));
      c.max_row_violation = max_of(c.max_row_violation, std::fabs(rows(i)) - p.row_limit(i));
    }
  }
  c.max_box_violation = -INFINITY;
  for (int k = 0; k < kHorizon; ++k) {
    // w = fmin(a, fmax(-a, t)) with the same result for every t (NaN t gives -a), inlined.
    const double t = u(k) - g(k) / mu;
    const double w_low = t > -a ? t : -a;
    const double w = w_low < a ? w_low : a;
    const double d = w - u(k);
    gap -= g(k) * d + 0.5 * mu * d * d;  // box part of the dual bound, >= 0 for u in the box
    box_magnitude += std::fabs(g(k) * d) + 0.5 * mu * d * d;
    c.max_box_violation = max_of(c.max_box_violation, std::fabs(u(k)) - a);
  }
  // Rounding allowance: each term and the sums carry a few ulps of their magnitude. g is an O(N)
  // recursion: 64 eps of the box part is generous for N = 30. A row is q_0 + (k + 1) Ts qd_0 plus
  // the inputs' part, small beside it (|S U| <= 0.5 rad over 150 ms at the velocity limits, its
  // recursion's error ~N eps of that): a few ulps of |s|, and m - s is exact near the limit
  // (Sterbenz). 16 eps of the complementarity part covers it; with 64 there, the allowance alone
  // (1.6e-12 for a joint pressed against its limit, sum |y| = 19, V* = 6e-6) exceeded what the
  // certificate may grant, though the gap was 4e-23.
  constexpr double kEps = 2.220446049250313e-16;
  c.suboptimality_bound = gap + 16.0 * kEps * row_magnitude + 64.0 * kEps * box_magnitude;
  return c;
}

bool certificate_accepts(const QpCertificate& c, double objective) {
  // V* >= V(U) - gap, so gap <= eps_rel (V(U) - gap) + eps_abs proves the relative statement.
  const double lower = std::fmax(0.0, objective - c.suboptimality_bound);
  return c.suboptimality_bound <= generated::kCertifiedRelativeSuboptimality * lower +
                                      generated::kCertifiedAbsoluteSuboptimality &&
         c.max_row_violation <= generated::kPrimalTolerance && c.max_box_violation <= 0.0;
}

}  // namespace needle::mpc
