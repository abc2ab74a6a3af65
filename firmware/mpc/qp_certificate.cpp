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
  double gap = 0.0, magnitude = 0.0;  // magnitude: sum of |terms|, scales the rounding allowance
  c.max_row_violation = -INFINITY;
  if (y_zero) {  // the complementarity terms are exactly zero
    for (int i = 0; i < kStateRows; ++i)
      c.max_row_violation = max_of(c.max_row_violation, std::fabs(rows(i)) - p.row_limit(i));
  } else {
    for (int i = 0; i < kStateRows; ++i) {
      gap +=
          std::fabs(y(i)) * p.row_limit(i) - y(i) * rows(i);  // complementarity, >= 0 if feasible
      magnitude += std::fabs(y(i)) * (p.row_limit(i) + std::fabs(rows(i)));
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
    magnitude += std::fabs(g(k) * d) + 0.5 * mu * d * d;
    c.max_box_violation = max_of(c.max_box_violation, std::fabs(u(k)) - a);
  }
  // Rounding allowance: each term and the sums carry a few ulps of their magnitude (the rows and
  // g themselves are O(N) recursions); 64 eps of the total is generous for N = 30.
  c.suboptimality_bound = gap + 64.0 * 2.220446049250313e-16 * magnitude;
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
