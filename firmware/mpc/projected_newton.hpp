#pragma once
// The inner solver of the joint QP: one projected Newton step (Bertsekas 1982) on the augmented
// Lagrangian of the state rows over the input box. Included only from firmware/mpc.
#include "firmware/mpc/joint_qp_internal.hpp"

namespace needle::mpc::detail {

// One projected Newton step on the augmented Lagrangian from pt (penalties rho_rows, multipliers
// y as y / rho, see evaluate()); pt becomes the new iterate, trial is scratch. False if no descent
// was possible.
bool projected_newton_step(const JointProblem& p, const HorizonRows& rho_rows,
                           const HorizonRows& y_over_rho, AlPoint& pt, AlPoint& trial);

}  // namespace needle::mpc::detail
