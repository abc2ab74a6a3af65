#pragma once
// Damped least-squares resolution of a Cartesian velocity with a null-space preference:
//   qd = z + J^T (J J^T + lambda^2 I)^-1 (r - J z)
// For lambda = 0 this is qd = J+ r + (I - J+ J) z (J+ the Moore-Penrose inverse of a full-rank
// 6x7 J). Near a singularity lambda grows smoothly (Nakamura/Maciejewski schedule)
//   lambda^2 = max_damping^2 (1 - (sigma_min / threshold)^2)  for sigma_min < threshold
// which bounds |qd - z| <= |r - J z| / (2 lambda) and trades accuracy for a finite velocity; the
// Cartesian velocity not delivered, r - J qd = lambda^2 (J J^T + lambda^2 I)^-1 (r - J z),
// is returned as the accuracy loss.
#include <Eigen/Core>

#include "firmware/robot/types.hpp"

namespace needle::clik {

using CartesianVector = Eigen::Matrix<double, 6, 1>;  // (linear, angular)

// Computing sigma_min exactly (eigenvalues of J J^T) costs ~6x the rest of the solve. kWhenDamped
// first checks J J^T - threshold^2 I for positive definiteness (one 6x6 Cholesky): if it is,
// sigma_min > threshold, no damping is needed and sigma_min is not computed.
enum class SingularValue : unsigned char { kExact, kWhenDamped };

struct DampedSolution {
  robot::JointVector qd_rad_s;
  // sigma_min of J when singular_value_exact, else `threshold` as a certified lower bound.
  double min_singular_value;
  bool singular_value_exact;
  double damping;             // lambda used
  CartesianVector shortfall;  // r - J qd
  // y in qd = z + J^T y. For a joint j held at qd_j = 0 (its column zeroed), z_j + J_j^T y is
  // the descent direction of the least-squares objective in qd_j: where it would move.
  CartesianVector task_multiplier;
};

// nonzero_columns: how many of J's columns the caller left non-zero (joints locked at a limit
// have theirs zeroed). Below six, J has rank < 6: sigma_min = 0 without an eigenvalue solve.
DampedSolution solve_damped_least_squares(const robot::Jacobian& jacobian, const CartesianVector& r,
                                          const robot::JointVector& z,
                                          double singular_value_threshold, double max_damping,
                                          SingularValue mode = SingularValue::kExact,
                                          int nonzero_columns = kJoints);

}  // namespace needle::clik
