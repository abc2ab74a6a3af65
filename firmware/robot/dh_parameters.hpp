#pragma once
// Kinematic parameters of the KUKA LBR Med 7 R800 (kinematically the LBR iiwa 7 R800).
//
// Standard (distal) Denavit-Hartenberg, T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i), all a_i = 0,
// signs compatible with the KUKA/URDF joint directions (z_{i-1} is joint i's axis, A4 turns about
// the URDF link's -y). Source: shared/DESIGN.md section 3; checked against KDL on the
// lbr_fri_ros2_stack URDF (tests/data/lbr_kdl_oracle.json). The often copied table with
// alpha = (-,+,-,+,-,+,0) pi/2 matches only with q4 negated.
#include <array>

#include "firmware/robot/types.hpp"

namespace needle::robot {

struct DhRow {
  double d_m;
  double a_m;
  double alpha_rad;
  // Exact cos/sin of alpha (alpha is 0 or +-pi/2): keeps zeros exact instead of 6e-17.
  double cos_alpha;
  double sin_alpha;
};

inline constexpr std::array<DhRow, kJoints> kLbrMed7Dh = {{
    {0.340, 0.0, -kPi / 2, 0.0, -1.0},
    {0.000, 0.0, +kPi / 2, 0.0, +1.0},
    {0.400, 0.0, +kPi / 2, 0.0, +1.0},
    {0.000, 0.0, -kPi / 2, 0.0, -1.0},
    {0.400, 0.0, -kPi / 2, 0.0, -1.0},
    {0.000, 0.0, +kPi / 2, 0.0, +1.0},
    {0.126, 0.0, 0.0, 1.0, 0.0},
}};

}  // namespace needle::robot
