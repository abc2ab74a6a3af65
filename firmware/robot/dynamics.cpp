#include "firmware/robot/dynamics.hpp"

#include <Eigen/Cholesky>
#include <cmath>

namespace needle::robot {

namespace {

Eigen::Vector3d vec3(const Vector3Data& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

Eigen::Matrix3d rotation_of(const std::array<double, 9>& r) {
  Eigen::Matrix3d m;
  m << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  return m;
}

Eigen::Matrix3d inertia_of(const LinkInertial& link) {
  const std::array<double, 6>& i = link.inertia_kg_m2;  // ixx, ixy, ixz, iyy, iyz, izz
  Eigen::Matrix3d m;
  m << i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5];
  return m;
}

// Pose of link i's frame in its parent's frame at joint angle q (URDF convention:
// fixed origin, then rotation about the child-frame axis).
struct LinkTransform {
  Eigen::Matrix3d rotation;
  Eigen::Vector3d origin_m;
  Eigen::Vector3d axis;
};

LinkTransform link_transform(const JointFrame& joint, double q_rad) {
  const Eigen::Vector3d a = vec3(joint.axis);
  const double c = std::cos(q_rad), s = std::sin(q_rad);
  Eigen::Matrix3d a_cross;
  a_cross << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  const Eigen::Matrix3d about_axis =
      c * Eigen::Matrix3d::Identity() + s * a_cross + (1.0 - c) * (a * a.transpose());
  return LinkTransform{rotation_of(joint.origin_rotation) * about_axis, vec3(joint.origin_m), a};
}

// Recursive Newton-Euler in link coordinates; gravity enters as a base acceleration.
JointVector rne(const DynamicsParameters& p, const JointVector& q, const JointVector& qd,
                const JointVector& qdd, const Eigen::Vector3d& gravity_m_s2) {
  LinkTransform transforms[kJoints];
  Eigen::Vector3d link_force[kJoints];
  Eigen::Vector3d link_moment[kJoints];

  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_dot = Eigen::Vector3d::Zero();
  Eigen::Vector3d origin_acc = -gravity_m_s2;
  for (int i = 0; i < kJoints; ++i) {
    const LinkTransform t = link_transform(p.joints[static_cast<std::size_t>(i)], q(i));
    transforms[i] = t;
    const Eigen::Matrix3d rt = t.rotation.transpose();
    origin_acc =
        rt * (origin_acc + omega_dot.cross(t.origin_m) + omega.cross(omega.cross(t.origin_m)));
    const Eigen::Vector3d omega_parent = rt * omega;
    const Eigen::Vector3d joint_rate = t.axis * qd(i);
    omega = omega_parent + joint_rate;
    omega_dot = rt * omega_dot + t.axis * qdd(i) + omega_parent.cross(joint_rate);

    const LinkInertial& link = p.links[static_cast<std::size_t>(i)];
    const Eigen::Vector3d com = vec3(link.com_m);
    const Eigen::Matrix3d inertia = inertia_of(link);
    const Eigen::Vector3d com_acc =
        origin_acc + omega_dot.cross(com) + omega.cross(omega.cross(com));
    link_force[i] = link.mass_kg * com_acc;
    link_moment[i] = inertia * omega_dot + omega.cross(inertia * omega) + com.cross(link_force[i]);
  }

  JointVector tau;
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  // exerted on link i+1 by link i, frame i+1
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (int i = kJoints - 1; i >= 0; --i) {
    Eigen::Vector3d child_force = Eigen::Vector3d::Zero();
    Eigen::Vector3d child_moment = Eigen::Vector3d::Zero();
    if (i + 1 < kJoints) {
      const LinkTransform& child = transforms[i + 1];
      child_force = child.rotation * force;
      child_moment = child.rotation * moment + child.origin_m.cross(child_force);
    }
    force = link_force[i] + child_force;
    moment = link_moment[i] + child_moment;
    tau(i) = transforms[i].axis.dot(moment);
  }
  return tau;
}

// Base-frame kinematics of every link: frame rotation, origin, joint axis, COM.
struct LinkPosesInBase {
  Eigen::Matrix3d rotation[kJoints];
  Eigen::Vector3d origin_m[kJoints];
  Eigen::Vector3d axis[kJoints];
  Eigen::Vector3d com_m[kJoints];
};

LinkPosesInBase link_poses_in_base(const DynamicsParameters& p, const JointVector& q) {
  LinkPosesInBase poses;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (int i = 0; i < kJoints; ++i) {
    const LinkTransform t = link_transform(p.joints[static_cast<std::size_t>(i)], q(i));
    origin += rotation * t.origin_m;
    rotation = rotation * t.rotation;
    poses.rotation[i] = rotation;
    poses.origin_m[i] = origin;
    poses.axis[i] = rotation * t.axis;
    poses.com_m[i] = origin + rotation * vec3(p.links[static_cast<std::size_t>(i)].com_m);
  }
  return poses;
}

}  // namespace

JointVector inverse_dynamics(const DynamicsParameters& parameters, const JointVector& q,
                             const JointVector& qd, const JointVector& qdd) {
  return rne(parameters, q, qd, qdd, vec3(parameters.gravity_m_s2));
}

JointVector coriolis_times_qd(const DynamicsParameters& parameters, const JointVector& q,
                              const JointVector& qd) {
  return rne(parameters, q, qd, JointVector::Zero(), Eigen::Vector3d::Zero());
}

JointVector gravity_torque(const DynamicsParameters& parameters, const JointVector& q) {
  return rne(parameters, q, JointVector::Zero(), JointVector::Zero(),
             vec3(parameters.gravity_m_s2));
}

JointVector bias_torque(const DynamicsParameters& parameters, const JointVector& q,
                        const JointVector& qd) {
  return rne(parameters, q, qd, JointVector::Zero(), vec3(parameters.gravity_m_s2));
}

JointMatrix mass_matrix(const DynamicsParameters& parameters, const JointVector& q) {
  // Composite rigid bodies in base coordinates about the base origin: for links j..7 the mass m,
  // first moment h = sum m c and rotational inertia J_O. A unit acceleration of joint j (motion
  // S_j = [z_j; o_j x z_j]) needs the wrench [n; f] = I_O S_j; M_ij = S_i . [n; f] for i <= j.
  const LinkPosesInBase poses = link_poses_in_base(parameters, q);
  JointMatrix m;
  double mass = 0.0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_about_origin = Eigen::Matrix3d::Zero();
  for (int j = kJoints - 1; j >= 0; --j) {
    const LinkInertial& link = parameters.links[static_cast<std::size_t>(j)];
    const Eigen::Vector3d& c = poses.com_m[j];
    mass += link.mass_kg;
    first_moment += link.mass_kg * c;
    inertia_about_origin +=
        poses.rotation[j] * inertia_of(link) * poses.rotation[j].transpose() +
        link.mass_kg * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());

    const Eigen::Vector3d& z_j = poses.axis[j];
    const Eigen::Vector3d v_j = poses.origin_m[j].cross(z_j);
    const Eigen::Vector3d n = inertia_about_origin * z_j + first_moment.cross(v_j);
    const Eigen::Vector3d f = mass * v_j - first_moment.cross(z_j);
    for (int i = 0; i <= j; ++i) {
      const Eigen::Vector3d& z_i = poses.axis[i];
      const double m_ij = z_i.dot(n) + poses.origin_m[i].cross(z_i).dot(f);
      m(i, j) = m_ij;
      m(j, i) = m_ij;
    }
  }
  return m;
}

double potential_energy_J(const DynamicsParameters& parameters, const JointVector& q) {
  const LinkPosesInBase poses = link_poses_in_base(parameters, q);
  const Eigen::Vector3d g = vec3(parameters.gravity_m_s2);
  double energy = 0.0;
  for (int i = 0; i < kJoints; ++i)
    energy -= parameters.links[static_cast<std::size_t>(i)].mass_kg * g.dot(poses.com_m[i]);
  return energy;
}

double kinetic_energy_J(const DynamicsParameters& parameters, const JointVector& q,
                        const JointVector& qd) {
  return 0.5 * qd.dot(mass_matrix(parameters, q) * qd);
}

JointMatrix mass_matrix_with_rotors(const DynamicsParameters& parameters, const JointVector& q) {
  JointMatrix m = mass_matrix(parameters, q);
  for (int j = 0; j < kJoints; ++j)
    m(j, j) += parameters.rotor_inertia_kg_m2[static_cast<std::size_t>(j)];
  return m;
}

JointVector inverse_dynamics_with_drives(const DynamicsParameters& parameters, const JointVector& q,
                                         const JointVector& qd, const JointVector& qdd) {
  JointVector tau = inverse_dynamics(parameters, q, qd, qdd) + friction_torque(parameters, qd);
  for (int j = 0; j < kJoints; ++j)
    tau(j) += parameters.rotor_inertia_kg_m2[static_cast<std::size_t>(j)] * qdd(j);
  return tau;
}

JointVector forward_dynamics(const DynamicsParameters& parameters, const JointVector& q,
                             const JointVector& qd, const JointVector& tau_Nm) {
  const JointVector rhs = tau_Nm - bias_torque(parameters, q, qd) - friction_torque(parameters, qd);
  return mass_matrix_with_rotors(parameters, q).llt().solve(rhs);
}

}  // namespace needle::robot
