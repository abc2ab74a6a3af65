#pragma once
// The joint QP by a primal-dual active-set method on the faces of the input box, with at most one
// kind of state row held: the position rows of stages 1..K on one limit (a "held prefix"),
// started from the warm start's face. The held rows fix u_0..u_{K-1} (q_{k+1} = +-q_max gives u_k
// from the state before it), the free inputs' face system H_FF u_F = -(f + H u)_F is solved by the
// Riccati recursion (face_riccati.hpp, O(N)) and the held rows' multipliers follow from the
// stationarity of the inputs they fix by one backward pass, O(K). Taken when the shifted previous
// solution holds no state row (a joint saturating its acceleration) or exactly such a prefix (a
// joint held on its position limit by a reference beyond it). Other rows are only checked: a
// point that leaves one is not returned. Included only from firmware/mpc.
#include "firmware/mpc/joint_qp_internal.hpp"

namespace needle::mpc::detail {

// u in the box with its rows, grad V, the state rows' multipliers y and the Lagrangian's gradient
// grad V + S'y: the residuals and the certificate. True (out complete, status converged or
// softened) if the certificate accepts (every row within the primal tolerance, the duality gap
// small). tolerance: of the projected gradient (the solver's stationarity tolerance here).
bool accept_face_point(const JointProblem& p, const HorizonInputs& u, const HorizonRows& y,
                       const HorizonRows& rows, const HorizonInputs& gradient,
                       const HorizonInputs& lagrangian_gradient, double tolerance,
                       JointSolution& out);

// Up to kMaxFaceChanges changes of the face from the warm start's (its inputs on a bound fixed,
// its held prefix if its multipliers are non-zero exactly on q_1..q_K on one side): a free input
// the face's minimiser moves past its bound is fixed there (primal step to the first one met); a
// position row q_{K+1} it takes past the prefix's limit extends the prefix; a fixed input whose
// gradient points into the box is released and a last prefix row with a wrong-signed multiplier
// is dropped (dual steps). True (out complete) at a certified optimum; false if the warm start
// holds other rows, another row is left, or the changes run out.
inline constexpr int kMaxFaceChanges = 8;
bool solve_on_box_faces(const JointProblem& p, const JointWarmStart& warm, double tolerance,
                        JointSolution& out);

}  // namespace needle::mpc::detail
