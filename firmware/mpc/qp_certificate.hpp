#pragma once
// A-posteriori suboptimality certificate of one joint's QP, from weak Lagrangian duality.
//
// For ANY inputs U and ANY row multipliers y (sign + on upper limits) the dual function
//   d(y) = min_{|W|<=a} V(W) + sum_i (y_i s_i(W) - |y_i| m_i)  <=  V*
// (for feasible W, y_i s_i <= |y_i| m_i). phi(W) = V(W) + y's(W) is mu-strongly convex
// (mu = lambda_min(H), generated) with gradient g = grad V + S'y, so for any U
//   min_box phi >= phi(U) + sum_k min_{|w|<=a} [g_k (w - u_k) + mu/2 (w - u_k)^2]   (separable).
// Subtracting from V(U) gives the bound, computed as a sum of small non-negative terms (never as
// the difference of two large objectives, which would lose the digits that matter):
//   V(U) - V*  <=  gap = sum_i (|y_i| m_i - y_i s_i(U)) + sum_k c_k,
//   c_k = -(g_k d_k + mu/2 d_k^2),  d_k = clamp(u_k - g_k / mu, -a, a) - u_k.
// The bound holds in exact arithmetic; rounding enters at the level of eps_mach times the
// magnitudes of the terms. Feasibility is certified separately (max_row_violation).
#include "firmware/mpc/joint_qp.hpp"

namespace needle::mpc {

struct QpCertificate {
  double suboptimality_bound = 0.0;  // gap >= V(U) - V* of the problem as built (softened limits)
  double max_row_violation = 0.0;    // max(|s_i| - m_i), <= 0 when U meets every row
  double max_box_violation = 0.0;    // max(|u_k| - a)
};

// The certificate of (U, y) for problem p.
QpCertificate certify_solution(const JointProblem& p, const HorizonInputs& u, const HorizonRows& y);

// The same certificate from an evaluation of U the caller already has: `rows` = s(U) and
// `objective_gradient` = grad V(U) exactly as detail::objective_gradient(p, u, ...) returns them
// (certify_solution is this after that call; the result is bit-identical). S'y is added here,
// and skipped when y = 0 (it is then exactly zero).
QpCertificate certify_evaluated(const JointProblem& p, const HorizonInputs& u, const HorizonRows& y,
                                const HorizonRows& rows, const HorizonInputs& objective_gradient);

// True when the certificate proves V(U) - V* <= eps_rel V* + eps_abs (generated tolerances) and
// U meets rows and box within the primal tolerance.
bool certificate_accepts(const QpCertificate& c, double objective);

}  // namespace needle::mpc
