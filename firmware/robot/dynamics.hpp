#pragma once
// Rigid-body dynamics of the arm: M(q) qdd + C(q, qd) qd + g(q) = tau_rigid, and the drive model
// on top of it: tau = tau_rigid + diag(rotor inertia) qdd + friction(qd).
//
// inverse_dynamics, mass_matrix, coriolis_times_qd, gravity_torque, bias_torque and the energies
// are RIGID-BODY ONLY: they include neither rotor inertia nor friction (the same model as KDL's
// ChainIdSolver_RNE / ChainDynParam, against which they are tested). The *_with_rotors /
// *_with_drives functions and forward_dynamics add the reflected rotor inertia and friction of
// the parameter set.
//
// Link frames, inertias and gravity come from the DynamicsParameters (dynamics_parameters.hpp);
// the parameters must pass is_physically_consistent. Joint states are not range-checked here.
#include "firmware/robot/dynamics_parameters.hpp"
#include "firmware/robot/friction.hpp"
#include "firmware/robot/types.hpp"

namespace needle::robot {

// Recursive Newton-Euler: tau = M(q) qdd + C(q, qd) qd + g(q)  [Nm]. Rigid body only.
JointVector inverse_dynamics(const DynamicsParameters& parameters, const JointVector& q,
                             const JointVector& qd, const JointVector& qdd);

// Joint-space inertia matrix M(q) [kg m^2] (composite rigid body algorithm). Rigid body only.
JointMatrix mass_matrix(const DynamicsParameters& parameters, const JointVector& q);

// Coriolis and centrifugal torque C(q, qd) qd [Nm] (RNE with qdd = 0, no gravity).
JointVector coriolis_times_qd(const DynamicsParameters& parameters, const JointVector& q,
                              const JointVector& qd);

// Gravity torque g(q) [Nm] (RNE with qd = qdd = 0).
JointVector gravity_torque(const DynamicsParameters& parameters, const JointVector& q);

// C(q, qd) qd + g(q) from one RNE pass [Nm].
JointVector bias_torque(const DynamicsParameters& parameters, const JointVector& q,
                        const JointVector& qd);

// Potential energy of the links in the parameters' gravity field [J] (zero at the base origin),
// and kinetic energy 1/2 qd' M(q) qd [J]. Rigid body only; for energy and passivity checks.
double potential_energy_J(const DynamicsParameters& parameters, const JointVector& q);
double kinetic_energy_J(const DynamicsParameters& parameters, const JointVector& q,
                        const JointVector& qd);

// M(q) + diag(rotor inertia): the inertia the drives see [kg m^2].
JointMatrix mass_matrix_with_rotors(const DynamicsParameters& parameters, const JointVector& q);

// Drive-side inverse dynamics: inverse_dynamics + diag(rotor inertia) qdd + friction(qd) [Nm].
JointVector inverse_dynamics_with_drives(const DynamicsParameters& parameters, const JointVector& q,
                                         const JointVector& qd, const JointVector& qdd);

// Forward dynamics of the drive model: the qdd [rad/s^2] with
// inverse_dynamics_with_drives(q, qd, qdd) = tau (Cholesky of M + diag(rotor inertia)).
JointVector forward_dynamics(const DynamicsParameters& parameters, const JointVector& q,
                             const JointVector& qd, const JointVector& tau_Nm);

}  // namespace needle::robot
