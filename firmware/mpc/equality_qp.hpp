#pragma once
// The exact solve of the active-set polish: the equality-constrained QP on the free inputs by a
// null-space method (Householder QR of the active rows). Included only from firmware/mpc.
//
// Null-space method on the free inputs F with the m active rows A (m <= |F|): QR of A' = Q R,
// u_F = Q (y1, y2) with R' y1 = t (the rows' targets) and (Q'H_FF Q)_22 y2 = (Q'r)_2 - (Q'H_FF
// Q)_21 y1, then R lambda = Q1'(r - H_FF u_F). The position rows near the end of the horizon are
// nearly dependent (q_k and q_{k+1} differ by Ts qd_k); a range-space (Schur complement A H^-1 A')
// solve squares their condition number and returned multipliers of the wrong sign and size.
#include <cstdint>

#include "firmware/mpc/dense_factorisation.hpp"

namespace needle::mpc::detail {

enum class EqualityQpOutcome : std::uint8_t {
  kSolved,
  kDependentRows,        // the active rows are (numerically) linearly dependent
  kNotPositiveDefinite,  // H_FF or its reduction to the null space is not SPD
};

// Solves H_FF u_F - r + A' lambda = 0, A u_F = t for n_free inputs and n_rows <= n_free rows.
// h_ff: the full n_free x n_free block (overwritten when n_rows = 0); rhs = r; a_transposed: A'
// stored as in householder_qr (row c = active row c over the free inputs; overwritten); target = t.
EqualityQpOutcome solve_equality_qp(DenseBlock& h_ff, const double (&rhs)[kHorizon],
                                    DenseBlock& a_transposed, const double (&target)[kHorizon],
                                    int n_free, int n_rows, double (&u_free)[kHorizon],
                                    double (&lambda)[kHorizon]);

}  // namespace needle::mpc::detail
