// Composition of the Cartesian reference (firmware/clik/target_motion.hpp) against Eigen's
// AngleAxis and central finite differences in time.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "firmware/clik/target_motion.hpp"
#include "tests/clik/clik_test_helpers.hpp"

namespace needle::clik::test {
namespace {

Eigen::Matrix3d angle_axis(const Eigen::Vector3d& v) {
  return v.norm() > 0.0 ? Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix()
                        : Eigen::Matrix3d::Identity();
}

// Angular velocity from a rotation history: vee(dR/dt R^T) by central differences.
Eigen::Vector3d angular_velocity_fd(const Eigen::Matrix3d& before, const Eigen::Matrix3d& after,
                                    double dt) {
  const Eigen::AngleAxisd delta(after * before.transpose());
  return delta.angle() * delta.axis() / dt;
}

TEST(ClikTargetMotion, RotationFromVectorMatchesAngleAxis) {
  std::mt19937 engine(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (double scale : {1e-9, 1e-5, 1e-3, 0.1, 1.0, 3.0}) {
    for (int n = 0; n < 20; ++n) {
      const Eigen::Vector3d v = scale * Eigen::Vector3d(unit(engine), unit(engine), unit(engine));
      EXPECT_LE((rotation_from_vector(v) - angle_axis(v)).cwiseAbs().maxCoeff(),
                1e-15 + 1e-15 * scale);
    }
  }
  EXPECT_EQ(rotation_from_vector(Eigen::Vector3d::Zero()), Eigen::Matrix3d::Identity());
}

TEST(ClikTargetMotion, LeftJacobianMapsRotationVectorRatesToAngularVelocity) {
  std::mt19937 engine(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double dt = 1e-6;
  for (double scale : {1e-6, 1e-3, 0.05, 0.5, 2.0}) {
    for (int n = 0; n < 20; ++n) {
      const Eigen::Vector3d theta =
          scale * Eigen::Vector3d(unit(engine), unit(engine), unit(engine));
      const Eigen::Vector3d rate(unit(engine), unit(engine), unit(engine));
      const Eigen::Vector3d expected = angular_velocity_fd(angle_axis(theta - dt * rate),
                                                           angle_axis(theta + dt * rate), 2.0 * dt);
      EXPECT_LE((so3_left_jacobian(theta) * rate - expected).norm(), 1e-8) << "scale " << scale;
    }
  }
}

TEST(ClikTargetMotion, ComposedVelocityIsTheTimeDerivativeOfTheComposedPose) {
  // A moving path pose (translating and turning) displaced by the sinusoidal target motion.
  const Eigen::Vector3d goal(0.6, 0.05, 0.12);
  const SinusoidalMotion motion;
  auto path_at = [](double t) {
    PathSample s;
    s.q_rad.setZero();
    s.qd_rad_s.setZero();
    s.qdd_rad_s2.setZero();
    const Eigen::Vector3d w(0.1, -0.2, 0.05);
    s.tool_rotation = angle_axis(w * t) * angle_axis(Eigen::Vector3d(3.0, 0.1, 0.0));
    s.tool_position_m =
        Eigen::Vector3d(0.62, 0.05, 0.22) + t * Eigen::Vector3d(-0.0007, 0.0, -0.005);
    s.tool_velocity_m_s = Eigen::Vector3d(-0.0007, 0.0, -0.005);
    s.tool_angular_velocity_rad_s = w;
    return s;
  };
  const double dt = 1e-5;
  for (double t : {0.0, 0.37, 1.1, 2.9}) {
    const CartesianReference now =
        compose_reference(path_at(t), goal, motion.mean(t), motion.rate(t));
    const CartesianReference before =
        compose_reference(path_at(t - dt), goal, motion.mean(t - dt), motion.rate(t - dt));
    const CartesianReference after =
        compose_reference(path_at(t + dt), goal, motion.mean(t + dt), motion.rate(t + dt));
    EXPECT_LE((now.velocity_m_s - (after.position_m - before.position_m) / (2 * dt)).norm(), 1e-9);
    EXPECT_LE(
        (now.angular_velocity_rad_s - angular_velocity_fd(before.rotation, after.rotation, 2 * dt))
            .norm(),
        1e-9);
    // The pose itself against the test's own composition (AngleAxis).
    const robot::Pose expected = expected_tip_pose(path_at(t), goal, motion.mean(t));
    EXPECT_LE((now.position_m - expected.position_m).norm(), 1e-15);
    EXPECT_LE((now.rotation - expected.rotation).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(ClikTargetMotion, NoMotionLeavesThePathUnchanged) {
  PathSample s;
  s.tool_rotation = angle_axis(Eigen::Vector3d(0.3, 2.0, -0.4));
  s.tool_position_m = Eigen::Vector3d(0.5, -0.1, 0.3);
  s.tool_velocity_m_s = Eigen::Vector3d(0.001, 0.002, -0.003);
  s.tool_angular_velocity_rad_s = Eigen::Vector3d(0.01, 0.0, 0.02);
  const Eigen::Matrix<double, 6, 1> zero = Eigen::Matrix<double, 6, 1>::Zero();
  const CartesianReference r = compose_reference(s, Eigen::Vector3d(0.6, 0.0, 0.1), zero, zero);
  EXPECT_EQ(r.position_m, s.tool_position_m);
  EXPECT_EQ(r.rotation, s.tool_rotation);
  EXPECT_EQ(r.velocity_m_s, s.tool_velocity_m_s);
  EXPECT_EQ(r.angular_velocity_rad_s, s.tool_angular_velocity_rad_s);
}

}  // namespace
}  // namespace needle::clik::test
