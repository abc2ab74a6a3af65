#pragma once
// The condensed double-integrator model of one joint, applied in O(N) by simulation instead of
// with the N x N matrices: rows s = s0 + S U and the adjoint S' a. Shared by the solver, its
// certificate and the fast-gradient method.
#include "firmware/mpc/joint_qp.hpp"

namespace needle::mpc::detail {

// s - s0 = S U (interleaved q_k, qd_k, k = 1..N), by simulating from rest.
void forced_rows(const HorizonInputs& u, HorizonRows& rows);

// g = S' a by the backward (adjoint) recursion of forced_rows.
void adjoint_rows(const HorizonRows& a, HorizonInputs& g);

// grad V(U) and the rows s(U) of the plain objective (no constraint terms).
void objective_gradient(const JointProblem& p, const HorizonInputs& u, HorizonRows& rows,
                        HorizonInputs& g);

// grad V(0) = f, the QP's linear term (rows at U = 0 are the free response): objective_gradient at
// U = 0 without simulating zero inputs; the same numbers.
void linear_term(const JointProblem& p, HorizonInputs& f);

// V(U) with the constant term, from the rows s(U) of U (as objective_gradient returns them): the
// same arithmetic as joint_objective, without simulating the rows again.
double objective_value(const JointProblem& p, const HorizonInputs& u, const HorizonRows& rows);

}  // namespace needle::mpc::detail
