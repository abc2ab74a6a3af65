#include "firmware/clik/clik_parameters.hpp"

#include <cmath>

#include "firmware/common/dimensions.hpp"
#include "firmware/robot/pose.hpp"

namespace needle::clik {

namespace {
bool positive(double x) { return std::isfinite(x) && x > 0.0; }
bool positive_vector(const robot::JointVector& v) {
  for (int j = 0; j < kJoints; ++j)
    if (!positive(v(j))) return false;
  return true;
}
}  // namespace

bool is_valid(const ClikParameters& p) {
  // K Ts < 2 is the stability bound of the Heun step (clik_parameters.hpp).
  const bool gains = positive(p.position_gain_1_s) && positive(p.orientation_gain_1_s) &&
                     p.position_gain_1_s * kSamplePeriod_s < 2.0 &&
                     p.orientation_gain_1_s * kSamplePeriod_s < 2.0 &&
                     std::isfinite(p.nullspace_posture_gain_1_s) &&
                     p.nullspace_posture_gain_1_s >= 0.0 &&
                     p.nullspace_posture_gain_1_s * kSamplePeriod_s < 1.0;
  const bool damping = positive(p.singular_value_threshold) && positive(p.max_damping) &&
                       p.corrector_iterations >= 1 &&
                       p.corrector_iterations <= kMaxCorrectorIterations;
  const bool bounds = positive(p.max_position_error_m) && positive(p.max_orientation_error_rad) &&
                      positive(p.max_target_displacement_m) &&
                      positive(p.max_target_rotation_rad) && positive(p.max_target_speed_m_s) &&
                      positive(p.max_target_rotation_rate_rad_s) &&
                      positive(p.rotation_orthonormality_tolerance);
  const bool geometry =
      p.goal_position_m.allFinite() && robot::is_valid_pose(p.flange_to_tool, 1e-9);
  const bool limits =
      positive_vector(p.limits.position_rad) && positive_vector(p.limits.velocity_rad_s) &&
      std::isfinite(p.position_limit_margin_rad) && p.position_limit_margin_rad >= 0.0 &&
      p.position_limit_margin_rad < p.limits.position_rad.minCoeff();
  return gains && damping && bounds && geometry && limits;
}

}  // namespace needle::clik
