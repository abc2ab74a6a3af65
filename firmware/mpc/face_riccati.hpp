#pragma once
// The Newton direction of the projected Newton method on one face of the input box, by a Riccati
// recursion over the horizon: O(N) with 2 x 2 matrices instead of forming the N x N face Hessian
// and factoring it, O(N^3). Included only from firmware/mpc.
#include "firmware/mpc/joint_qp_internal.hpp"

namespace needle::mpc::detail {

// Penalties rho_i of the rows the current piece of the augmented Lagrangian penalises, 0 for the
// others.
struct RowPenalties {
  double q[kN];   // row 2k: q_{k+1}
  double qd[kN];  // row 2k + 1: qd_{k+1}
  double braking[kBrakingRows];
};

// The face Hessian (H + sum_i rho_i s_i s_i')_FF factored by the backward Riccati pass: per free
// stage the feedback gains and 1 / pivot (all zero on a fixed stage), for further right-hand
// sides (solve_face).
struct FaceFactor {
  double gain_q[kN];
  double gain_qd[kN];
  double inverse_pivot[kN];
};

// d minimises 1/2 d'(H + sum_i rho_i s_i s_i') d + g'd over d with d_k = 0 on the fixed inputs,
// i.e. solves the face system (H + sum_i rho_i s_i s_i')_FF d_F = -g_F (H = kHessian), and keeps
// the factor. False if a pivot is not positive (the face Hessian is not numerically positive
// definite).
bool factor_and_solve_face(const RowPenalties& rho, const bool (&fixed)[kN],
                           const HorizonInputs& gradient, HorizonInputs& direction,
                           FaceFactor& factor);

// The same system for another gradient with the kept factor: O(N).
void solve_face(const FaceFactor& factor, const HorizonInputs& gradient, HorizonInputs& direction);

// factor_and_solve_face without keeping the factor (the projected Newton step).
bool face_newton_direction(const RowPenalties& rho, const bool (&fixed)[kN],
                           const HorizonInputs& gradient, HorizonInputs& direction);

}  // namespace needle::mpc::detail
