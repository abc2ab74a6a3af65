#include <cmath>

#include "firmware/mpc/horizon_model.hpp"
#include "firmware/mpc/joint_qp_internal.hpp"

namespace needle::mpc::detail {

void evaluate(const JointProblem& p, const HorizonRows& rho_rows, const HorizonRows& y_over_rho,
              const HorizonInputs& u, AlPoint& pt) {
  pt.u = u;
  forced_rows(u, pt.rows);
  pt.rows += p.free_response;
  HorizonRows a;
  double value = 0.0;
  for (int i = 0; i < kStateRows; ++i) {
    const double e = pt.rows(i) - p.reference(i);
    const double rho = rho_rows(i);
    const double z = pt.rows(i) + y_over_rho(i);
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

}  // namespace needle::mpc::detail
