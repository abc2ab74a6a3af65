#pragma once
// The joint QP by a primal-dual active-set method on the faces of its feasible set, started from
// the warm start's face (firmware/mpc/README.md, Solver step 2): inputs on bounds, and at most one
// kind of state row held on one limit, a "held prefix" (the position rows q_1..q_K, which fix
// u_0..u_{K-1}: q_{k+1} = +-q_max gives u_k from the state before it) or a "velocity run" (the rows
// qd_{s+1}..qd_{e+1}, held as the row qd_{s+1} with u_{s+1}..u_e = 0). The free inputs' face
// system H_FF u_F = -(f + H u)_F is solved by the Riccati recursion (face_riccati.hpp, O(N)), a
// run's held row by one more solve with the same factor; the held rows' multipliers follow from
// the stationarity of the inputs they fix by one backward pass. Taken when the shifted previous
// solution holds no state row (a joint saturating its acceleration), such a prefix (a joint held
// on its position limit by a reference beyond it) or such a run (a joint cruising into its
// velocity limit). Other rows are only checked: a point that leaves one is not returned.
// Included only from firmware/mpc.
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
// its held rows if its non-zero multipliers form a prefix or a run): a free input the face's
// minimiser moves past its bound is fixed there (primal step to the first one met); the first row
// it leaves joins the held rows if it is the prefix's next position row or a velocity row at an
// end of the run (with none held: q_1 starts a prefix, a velocity row a run); a bound input whose
// Lagrangian gradient points into the box is released, and a prefix's last row or a run's end row
// with a wrong-signed multiplier leaves (dual steps). True (out complete) at a certified optimum;
// false if the warm start holds other rows, another row is left, a wrong sign lies inside the
// held rows, or the changes run out.
inline constexpr int kMaxFaceChanges = 8;
bool solve_on_box_faces(const JointProblem& p, const JointWarmStart& warm, double tolerance,
                        JointSolution& out);

}  // namespace needle::mpc::detail
