#pragma once
// Dense factorisations of the joint QP solver on fixed kHorizon x kHorizon arrays (leading blocks
// used): no heap, no Eigen decompositions, loops over contiguous rows. Included only from
// firmware/mpc.
#include "firmware/mpc/joint_qp.hpp"

namespace needle::mpc::detail {

// Square work array of the solver: the leading n x n block is used.
using DenseBlock = double[kHorizon][kHorizon];

// In-place Cholesky of the leading n x n block (lower triangle) and solve; false if not SPD.
bool cholesky_solve(DenseBlock& m, int n, double (&rhs)[kHorizon]);

// Householder QR of the n x m matrix A (n >= m), stored transposed (column c of A in row c of
// `at`, so every loop runs over contiguous memory): reflector j (unit 2-norm, entries j..n-1) in
// row j of `reflector`, R in r_factor. False if a column is (numerically) dependent.
bool householder_qr(DenseBlock& at, int n, int m, DenseBlock& reflector, DenseBlock& r_factor);

// x <- Q' x and x <- Q x for the reflectors of householder_qr (Q = P_0 P_1 ... P_{m-1}).
void apply_reflectors_transposed(const DenseBlock& reflector, int n, int m, double* x);
void apply_reflectors(const DenseBlock& reflector, int n, int m, double* x);

}  // namespace needle::mpc::detail
