// Cortex-M7 self-test of the robot model: FK, Jacobian, dynamics and the orientation error
// against values known independently of this code (DH link lengths, KDL oracle numbers from
// tests/data/lbr_kdl_oracle.json, dynamics identities). Calling the hot functions here also
// makes the image's symbol check cover them.
#include <Eigen/Cholesky>
#include <cmath>

#include "firmware/robot/dynamics.hpp"
#include "firmware/robot/joint_limits.hpp"
#include "firmware/robot/kinematics.hpp"
#include "firmware/target/cortex_m7/selftests.hpp"

namespace {

using needle::robot::JointVector;

bool near(double a, double b, double tolerance) { return std::abs(a - b) <= tolerance; }

bool check_zero_pose() {
  // q = 0: arm straight up, flange at the sum of the DH offsets 0.34 + 0.4 + 0.4 + 0.126 m.
  const needle::robot::Pose flange = needle::robot::flange_pose(JointVector::Zero());
  const bool position_ok = near(flange.position_m.x(), 0.0, 1e-12) &&
                           near(flange.position_m.y(), 0.0, 1e-12) &&
                           near(flange.position_m.z(), 1.266, 1e-12);
  const bool rotation_ok =
      (flange.rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-12;
  // Lever arms of A2, A4 (turning about -y), A6 to the flange: 0.926, -0.526, 0.126 m.
  const needle::robot::Jacobian j =
      needle::robot::geometric_jacobian(JointVector::Zero(), needle::robot::identity_pose());
  const bool jacobian_ok =
      near(j(0, 1), 0.926, 1e-12) && near(j(0, 3), -0.526, 1e-12) && near(j(0, 5), 0.126, 1e-12);
  return position_ok && rotation_ok && jacobian_ok;
}

bool check_home_pose_against_kdl() {
  JointVector q;
  const double deg = needle::robot::kPi / 180.0;
  q << 0.0, 30 * deg, 0.0, -60 * deg, 0.0, 60 * deg, 0.0;  // oracle configuration C2_home
  const needle::robot::Pose flange = needle::robot::flange_pose(q);
  const bool fk_ok = near(flange.position_m.x(), 0.663, 1e-9) &&
                     near(flange.position_m.y(), 0.0, 1e-9) &&
                     near(flange.position_m.z(), 0.5772909606369362, 1e-9);
  const JointVector g = needle::robot::gravity_torque(needle::robot::med7_cad_parameters(), q);
  const bool gravity_ok =
      near(g(1), -40.19536192414546, 1e-9) && near(g(3), 17.6760159847899, 1e-9);
  return fk_ok && gravity_ok;
}

bool check_dynamics_identities() {
  const needle::robot::DynamicsParameters& p = needle::robot::med7_cad_parameters();
  JointVector q, qd, qdd;
  q << -1.0, -0.7, 1.2, 1.5, -0.9, -1.1, 2.0;
  qd << -0.5, 0.4, -0.3, 0.6, -0.8, 1.0, -1.2;
  qdd << 1.0, -1.5, 2.0, -2.5, 3.0, -3.5, 4.0;
  const needle::robot::JointMatrix m = needle::robot::mass_matrix(p, q);
  const JointVector rebuilt =
      m * qdd + needle::robot::coriolis_times_qd(p, q, qd) + needle::robot::gravity_torque(p, q);
  const bool rne_ok =
      (needle::robot::inverse_dynamics(p, q, qd, qdd) - rebuilt).cwiseAbs().maxCoeff() < 1e-9;
  const bool spd_ok =
      (m - m.transpose()).cwiseAbs().maxCoeff() < 1e-15 && m.llt().info() == Eigen::Success;
  const JointVector tau = needle::robot::inverse_dynamics_with_drives(p, q, qd, qdd);
  const bool forward_ok =
      (needle::robot::forward_dynamics(p, q, qd, tau) - qdd).cwiseAbs().maxCoeff() < 1e-9;
  return rne_ok && spd_ok && forward_ok;
}

bool check_orientation_error_at_the_wrap() {
  // Needle pointing down: C = pi - 1e-6 and C = -pi + 1e-6 are 2e-6 rad apart.
  const Eigen::Matrix3d a =
      needle::robot::rotation_from_euler_zyx_abc(Eigen::Vector3d(0.2, 0.1, 3.14159165358979));
  const Eigen::Matrix3d b =
      needle::robot::rotation_from_euler_zyx_abc(Eigen::Vector3d(0.2, 0.1, -3.14159165358979));
  return near(needle::robot::orientation_error_rad(a, b).norm(), 2e-6, 1e-10);
}

bool check_limits() {
  const needle::robot::JointLimits& limits = needle::robot::lbr_med7_limits();
  JointVector q = JointVector::Zero();
  q(2) = std::nan("");
  return needle::robot::check_position(limits, JointVector::Zero()).ok() &&
         !needle::robot::check_position(limits, q).ok();
}

}  // namespace

bool selftest_robot() {
  return check_zero_pose() && check_home_pose_against_kdl() && check_dynamics_identities() &&
         check_orientation_error_at_the_wrap() && check_limits();
}
