#include "firmware/robot/dynamics_parameters.hpp"

#include <cmath>

namespace needle::robot {

namespace {

bool finite3(const Vector3Data& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

// Principal-moment test without an eigen-solver: positive definite (Sylvester) and
// every moment no larger than the sum of the other two (checked on the diagonal, which
// is necessary; together with positive definiteness this rejects the usual typos).
bool plausible_inertia(const std::array<double, 6>& i) {
  const double ixx = i[0], ixy = i[1], ixz = i[2], iyy = i[3], iyz = i[4], izz = i[5];
  for (double value : i)
    if (!std::isfinite(value)) return false;
  const double minor2 = ixx * iyy - ixy * ixy;
  const double det =
      ixx * (iyy * izz - iyz * iyz) - ixy * (ixy * izz - iyz * ixz) + ixz * (ixy * iyz - iyy * ixz);
  if (!(ixx > 0.0 && minor2 > 0.0 && det > 0.0)) return false;
  return ixx <= iyy + izz && iyy <= ixx + izz && izz <= ixx + iyy;
}

bool orthonormal(const std::array<double, 9>& r) {
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      double dot = 0.0;
      for (int k = 0; k < 3; ++k)
        dot += r[static_cast<std::size_t>(3 * k + a)] * r[static_cast<std::size_t>(3 * k + b)];
      if (!(std::abs(dot - (a == b ? 1.0 : 0.0)) <= 1e-12)) return false;
    }
  }
  const double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                     r[2] * (r[3] * r[7] - r[4] * r[6]);
  return std::abs(det - 1.0) <= 1e-12;
}

}  // namespace

bool is_physically_consistent(const DynamicsParameters& p) {
  for (const JointFrame& joint : p.joints) {
    if (!finite3(joint.origin_m) || !finite3(joint.axis) || !orthonormal(joint.origin_rotation))
      return false;
    const double norm2 = joint.axis[0] * joint.axis[0] + joint.axis[1] * joint.axis[1] +
                         joint.axis[2] * joint.axis[2];
    if (!(std::abs(norm2 - 1.0) <= 1e-12)) return false;
  }
  for (const LinkInertial& link : p.links) {
    if (!(std::isfinite(link.mass_kg) && link.mass_kg > 0.0) || !finite3(link.com_m)) return false;
    if (!plausible_inertia(link.inertia_kg_m2)) return false;
  }
  for (int j = 0; j < kJoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (!(p.rotor_inertia_kg_m2[k] >= 0.0 && std::isfinite(p.rotor_inertia_kg_m2[k]))) return false;
    if (!(p.friction.viscous_Nm_s_rad[k] >= 0.0 && std::isfinite(p.friction.viscous_Nm_s_rad[k])))
      return false;
    if (!(p.friction.coulomb_Nm[k] >= 0.0 && std::isfinite(p.friction.coulomb_Nm[k]))) return false;
  }
  if (!(p.friction.coulomb_smoothing_rad_s > 0.0 &&
        std::isfinite(p.friction.coulomb_smoothing_rad_s)))
    return false;
  return finite3(p.gravity_m_s2);
}

}  // namespace needle::robot
