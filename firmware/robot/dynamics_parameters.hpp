#pragma once
// Inertial, drive and friction parameters of a 7-joint serial arm, as plain data.
//
// A parameter set carries its own joint frames because public inertial tables are given in the
// link frames of the model they come from (URDF convention: joint origin in the parent link
// frame, then a rotation about the joint axis given in the child frame; link inertial data in the
// child frame). Sets are constant-initialised aggregates (no constructors run); copy one and
// edit it to make a variant (e.g. for a simulator experiment), then check it with
// is_physically_consistent before use.
#include <array>

#include "firmware/common/dimensions.hpp"

namespace needle::robot {

using Vector3Data = std::array<double, 3>;
using JointData = std::array<double, kJoints>;

struct JointFrame {
  Vector3Data origin_m;                   // joint origin in the parent link frame
  Vector3Data origin_rpy_rad;             // as in the source URDF (documentation, tests)
  std::array<double, 9> origin_rotation;  // Rz(y) Ry(p) Rx(r) of origin_rpy_rad, row-major, exact
  Vector3Data axis;                       // unit joint axis in the child (joint) frame
};

struct LinkInertial {
  double mass_kg;
  Vector3Data com_m;                    // centre of mass in the link frame
  std::array<double, 6> inertia_kg_m2;  // ixx, ixy, ixz, iyy, iyz, izz about the COM (URDF order)
};

// tau_friction = viscous * qd + coulomb * tanh(qd / coulomb_smoothing_rad_s), per joint.
struct FrictionParameters {
  JointData viscous_Nm_s_rad;
  JointData coulomb_Nm;
  double coulomb_smoothing_rad_s;
};

struct DynamicsParameters {
  const char* name;
  std::array<JointFrame, kJoints> joints;
  std::array<LinkInertial, kJoints> links;
  // Motor rotor (+ gear) inertia reflected to the link side (gear ratio^2 * rotor inertia).
  JointData rotor_inertia_kg_m2;
  FrictionParameters friction;
  Vector3Data gravity_m_s2;  // in the base frame; (0, 0, -9.81) for a floor mount
};

// The controller's model: LBR Med 7 R800 CAD-derived inertial set (lbr-stack/lbr_fri_ros2_stack,
// med7_description.xacro, commit 4e5175f). Friction and rotor inertia: estimates (see
// parameter_sets.cpp), not identified on a unit.
const DynamicsParameters& med7_cad_parameters();

// The simulator's "truth": LBR iiwa 7 R800 from IFL-CAMP/iiwa_stack (iiwa7.urdf, commit 011eb2d,
// hand-estimated inertias; its gravity torque on A2 differs from the Med 7 set by ~16-19 %), with
// friction and rotor inertia differing from the controller's estimates by 10-20 %.
const DynamicsParameters& iiwa7_parameters();

// A milder alternative truth: LBR iiwa 7 R800 from lbr_fri_ros2_stack (iiwa7_description.xacro,
// commit 3a77085), the Med 7 geometry with ~3.7 % heavier links.
const DynamicsParameters& iiwa7_lbr_stack_parameters();

// Masses and COMs finite, masses > 0, every link inertia symmetric positive definite and
// satisfying the triangle inequalities, joint axes unit, origin rotations orthonormal,
// friction and rotor inertia >= 0, smoothing velocity > 0, gravity finite.
bool is_physically_consistent(const DynamicsParameters& parameters);

}  // namespace needle::robot
