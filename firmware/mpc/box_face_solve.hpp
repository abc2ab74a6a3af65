#pragma once
// The joint QP solved on the input box alone, by a primal-dual active-set method on the box's
// faces started from the warm start's face: each solve is the face system H_FF u_F = -(f + H u)_F
// by the Riccati recursion (face_riccati.hpp, no penalties), O(N). Taken when the shifted
// previous solution has no state row active, the common case of a joint saturating its
// acceleration. The state rows are only checked: a point that leaves one is not returned.
// Included only from firmware/mpc.
#include "firmware/mpc/joint_qp_internal.hpp"

namespace needle::mpc::detail {

// u in the box with its rows and grad V: the limit check, zero multipliers and the certificate.
// True (out complete, status converged or softened) if every row holds and the certificate
// accepts. tolerance: of the projected gradient (the solver's stationarity tolerance here).
bool accept_box_point(const JointProblem& p, const HorizonInputs& u, const HorizonRows& rows,
                      const HorizonInputs& gradient, double tolerance, JointSolution& out);

// Up to kMaxBoxFaceChanges face changes from the box projection of `start` (its inputs on a bound
// start fixed): a free input the face's minimiser moves past its bound is fixed there (primal
// step to the first one met), a fixed one whose gradient points inwards is released (dual step).
// True (out complete, as accept_box_point) at a certified optimum of the QP whose rows all hold.
inline constexpr int kMaxBoxFaceChanges = 8;
bool solve_on_box_faces(const JointProblem& p, const HorizonInputs& start, double tolerance,
                        JointSolution& out);

}  // namespace needle::mpc::detail
