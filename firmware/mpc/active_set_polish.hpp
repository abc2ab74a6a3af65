#pragma once
// The exact polish of the joint QP solver: the active set the augmented Lagrangian has identified
// (inputs at the box fixed, rows with a non-zero multiplier estimate as equalities) solved exactly
// and accepted only if it passes the KKT test. Included only from firmware/mpc.
#include "firmware/mpc/joint_qp_internal.hpp"

namespace needle::mpc::detail {

// Exact solve on the active set of pt (linear: the QP's linear term f; tolerance: of the projected
// Lagrangian gradient). True with result (evaluated with rho_rows and y_out) and the multipliers
// y_out if a KKT point was found; false leaves the augmented-Lagrangian iterate to continue.
bool polish_active_set(const JointProblem& p, const HorizonRows& rho_rows,
                       const HorizonInputs& linear, const AlPoint& pt, double tolerance,
                       AlPoint& result, HorizonRows& y_out);

}  // namespace needle::mpc::detail
