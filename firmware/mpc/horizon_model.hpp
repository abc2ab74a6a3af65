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
void objective_gradient(const JointProblem& p, const HorizonInputs& u, HorizonRows& rows, HorizonInputs& g);

}  // namespace needle::mpc::detail
