// Structural properties of the dynamics at 100 random states, for every parameter set:
// M symmetric positive definite, RNE == M qdd + C qd + g, M from CRBA == M from RNE columns,
// g = dU/dq, qd' C qd = 1/2 qd' Mdot qd (passivity), drive model and forward dynamics.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "firmware/robot/dynamics.hpp"
#include "tests/robot/robot_test_helpers.hpp"

namespace needle::robot {
namespace {

constexpr int kStates = 100;

struct NamedSet {
  const char* name;
  const DynamicsParameters* parameters;
};

class DynamicsProperties : public ::testing::TestWithParam<NamedSet> {
 protected:
  const DynamicsParameters& p() const { return *GetParam().parameters; }
};

TEST_P(DynamicsProperties, ParameterSetIsPhysicallyConsistent) {
  EXPECT_TRUE(is_physically_consistent(p()));
}

TEST_P(DynamicsProperties, JointOriginRotationsEqualTheirRpy) {
  for (const JointFrame& joint : p().joints) {
    const auto& rpy = joint.origin_rpy_rad;
    const Eigen::Matrix3d expected = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                                      Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                                         .toRotationMatrix();
    Eigen::Matrix3d stored;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        stored(r, c) = joint.origin_rotation[static_cast<std::size_t>(3 * r + c)];
    EXPECT_LT(test::max_abs(stored - expected), 1e-15);
  }
}

TEST_P(DynamicsProperties, MassMatrixIsSymmetricPositiveDefinite) {
  test::RandomJointStates random(11);
  for (int n = 0; n < kStates; ++n) {
    const JointVector q = random.position();
    const JointMatrix m = mass_matrix(p(), q);
    EXPECT_LT(test::max_abs(m - m.transpose()), 1e-15) << "state " << n;
    const Eigen::SelfAdjointEigenSolver<JointMatrix> eigen(m);
    EXPECT_GT(eigen.eigenvalues().minCoeff(), 1e-6) << "state " << n;
    EXPECT_EQ(Eigen::LLT<JointMatrix>(m).info(), Eigen::Success) << "state " << n;
  }
}

TEST_P(DynamicsProperties, InverseDynamicsEqualsMassCoriolisGravity) {
  test::RandomJointStates random(12);
  for (int n = 0; n < kStates; ++n) {
    const JointVector q = random.position(), qd = random.velocity(), qdd = random.acceleration();
    const JointVector reconstructed =
        mass_matrix(p(), q) * qdd + coriolis_times_qd(p(), q, qd) + gravity_torque(p(), q);
    EXPECT_LT(test::max_abs(inverse_dynamics(p(), q, qd, qdd) - reconstructed), 1e-9)
        << "state " << n;
    EXPECT_LT(test::max_abs(bias_torque(p(), q, qd) - coriolis_times_qd(p(), q, qd) -
                            gravity_torque(p(), q)),
              1e-12);
  }
}

// Two different algorithms: CRBA (mass_matrix) and unit-acceleration RNE columns.
TEST_P(DynamicsProperties, CompositeRigidBodyMatchesRneColumns) {
  test::RandomJointStates random(13);
  for (int n = 0; n < 20; ++n) {
    const JointVector q = random.position();
    const JointMatrix m = mass_matrix(p(), q);
    const JointVector g = gravity_torque(p(), q);
    for (int c = 0; c < kJoints; ++c) {
      const JointVector column =
          inverse_dynamics(p(), q, JointVector::Zero(), JointVector::Unit(c)) - g;
      EXPECT_LT(test::max_abs(m.col(c) - column), 1e-12) << "state " << n << " column " << c;
    }
  }
}

TEST_P(DynamicsProperties, GravityIsTheGradientOfPotentialEnergy) {
  test::RandomJointStates random(14);
  constexpr double h = 1e-6;
  for (int n = 0; n < 20; ++n) {
    const JointVector q = random.position();
    JointVector gradient;
    for (int c = 0; c < kJoints; ++c) {
      JointVector qp = q, qm = q;
      qp(c) += h;
      qm(c) -= h;
      gradient(c) = (potential_energy_J(p(), qp) - potential_energy_J(p(), qm)) / (2 * h);
    }
    EXPECT_LT(test::max_abs(gravity_torque(p(), q) - gradient), 1e-7) << "state " << n;
  }
}

// Mdot - 2C is skew-symmetric, so qd' C qd = 1/2 qd' Mdot qd (Mdot along qd by central
// differences).
TEST_P(DynamicsProperties, CoriolisPowerMatchesMassMatrixRate) {
  test::RandomJointStates random(15);
  constexpr double h = 1e-6;
  for (int n = 0; n < kStates; ++n) {
    const JointVector q = random.position(), qd = random.velocity();
    const JointMatrix m_dot =
        (mass_matrix(p(), q + h * qd) - mass_matrix(p(), q - h * qd)) / (2 * h);
    const double expected = 0.5 * qd.dot(m_dot * qd);
    EXPECT_NEAR(qd.dot(coriolis_times_qd(p(), q, qd)), expected, 1e-7) << "state " << n;
  }
}

TEST_P(DynamicsProperties, CoriolisIsQuadraticInVelocity) {
  test::RandomJointStates random(16);
  for (int n = 0; n < 20; ++n) {
    const JointVector q = random.position(), qd = random.velocity();
    EXPECT_LT(
        test::max_abs(coriolis_times_qd(p(), q, 2.0 * qd) - 4.0 * coriolis_times_qd(p(), q, qd)),
        1e-12);
    EXPECT_LT(test::max_abs(coriolis_times_qd(p(), q, -qd) - coriolis_times_qd(p(), q, qd)), 1e-12);
  }
}

TEST_P(DynamicsProperties, KineticEnergyIsHalfQdMQd) {
  test::RandomJointStates random(17);
  for (int n = 0; n < 10; ++n) {
    const JointVector q = random.position(), qd = random.velocity();
    EXPECT_NEAR(kinetic_energy_J(p(), q, qd), 0.5 * qd.dot(mass_matrix(p(), q) * qd), 1e-12);
    EXPECT_GT(kinetic_energy_J(p(), q, qd), 0.0);
  }
}

TEST_P(DynamicsProperties, DriveModelAddsRotorInertiaAndFriction) {
  test::RandomJointStates random(18);
  JointVector rotor;
  for (int j = 0; j < kJoints; ++j) rotor(j) = p().rotor_inertia_kg_m2[static_cast<std::size_t>(j)];
  for (int n = 0; n < 20; ++n) {
    const JointVector q = random.position(), qd = random.velocity(), qdd = random.acceleration();
    const JointVector expected =
        inverse_dynamics(p(), q, qd, qdd) + rotor.cwiseProduct(qdd) + friction_torque(p(), qd);
    EXPECT_LT(test::max_abs(inverse_dynamics_with_drives(p(), q, qd, qdd) - expected), 1e-12);
    const JointMatrix with_rotors = mass_matrix_with_rotors(p(), q);
    EXPECT_LT(test::max_abs(with_rotors - mass_matrix(p(), q) - JointMatrix(rotor.asDiagonal())),
              1e-15);
  }
}

TEST_P(DynamicsProperties, ForwardDynamicsInvertsDriveInverseDynamics) {
  test::RandomJointStates random(19);
  for (int n = 0; n < kStates; ++n) {
    const JointVector q = random.position(), qd = random.velocity(), qdd = random.acceleration();
    const JointVector tau = inverse_dynamics_with_drives(p(), q, qd, qdd);
    EXPECT_LT(test::max_abs(forward_dynamics(p(), q, qd, tau) - qdd), 1e-9) << "state " << n;
  }
}

INSTANTIATE_TEST_SUITE_P(AllSets, DynamicsProperties,
                         ::testing::Values(NamedSet{"med7_cad", &med7_cad_parameters()},
                                           NamedSet{"iiwa7", &iiwa7_parameters()},
                                           NamedSet{"iiwa7_lbr_stack",
                                                    &iiwa7_lbr_stack_parameters()}),
                         [](const ::testing::TestParamInfo<NamedSet>& param_info) {
                           return std::string(param_info.param.name);
                         });

// --- friction --------------------------------------------------------------------------------

TEST(Friction, IsOddZeroAtRestAndViscousPlusCoulombWhenFast) {
  const DynamicsParameters& p = med7_cad_parameters();
  EXPECT_EQ(test::max_abs(friction_torque(p, JointVector::Zero())), 0.0);
  const JointVector fast = JointVector::Constant(1.0);  // 100 x the smoothing velocity
  JointVector expected_fast;
  for (int j = 0; j < kJoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    expected_fast(j) = p.friction.viscous_Nm_s_rad[k] * 1.0 + p.friction.coulomb_Nm[k];
  }
  EXPECT_LT(test::max_abs(friction_torque(p, fast) - expected_fast), 1e-12);
  EXPECT_EQ(test::max_abs(friction_torque(p, -fast) + friction_torque(p, fast)), 0.0);
}

TEST(Friction, SlopeAtRestIsViscousPlusCoulombOverSmoothing) {
  const DynamicsParameters& p = med7_cad_parameters();
  constexpr double h = 1e-7;
  const JointVector slope = (friction_torque(p, JointVector::Constant(h)) -
                             friction_torque(p, JointVector::Constant(-h))) /
                            (2 * h);
  for (int j = 0; j < kJoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const double expected = p.friction.viscous_Nm_s_rad[k] +
                            p.friction.coulomb_Nm[k] / p.friction.coulomb_smoothing_rad_s;
    EXPECT_NEAR(slope(j), expected, 1e-6 * expected);
  }
}

// --- parameter validation ----------------------------------------------------------------------

TEST(ParameterValidation, RejectsBrokenSets) {
  auto broken = [](auto edit) {
    DynamicsParameters p = med7_cad_parameters();
    edit(p);
    return is_physically_consistent(p);
  };
  EXPECT_TRUE(broken([](DynamicsParameters&) {}));
  EXPECT_FALSE(broken([](DynamicsParameters& p) { p.links[2].mass_kg = 0.0; }));
  EXPECT_FALSE(broken([](DynamicsParameters& p) { p.links[2].mass_kg = std::nan(""); }));
  EXPECT_FALSE(broken([](DynamicsParameters& p) { p.links[1].inertia_kg_m2[0] = -0.01; }));
  EXPECT_FALSE(
      broken([](DynamicsParameters& p) { p.links[1].inertia_kg_m2[5] = 1.0; }));  // triangle
  EXPECT_FALSE(broken([](DynamicsParameters& p) { p.links[4].com_m[1] = INFINITY; }));
  EXPECT_FALSE(broken([](DynamicsParameters& p) { p.joints[3].axis = {0.0, -1.1, 0.0}; }));
  EXPECT_FALSE(broken([](DynamicsParameters& p) { p.joints[3].origin_rotation[0] = -1.0; }));
  EXPECT_FALSE(broken([](DynamicsParameters& p) { p.rotor_inertia_kg_m2[6] = -0.1; }));
  EXPECT_FALSE(broken([](DynamicsParameters& p) { p.friction.viscous_Nm_s_rad[0] = -0.1; }));
  EXPECT_FALSE(broken([](DynamicsParameters& p) { p.friction.coulomb_Nm[0] = -0.1; }));
  EXPECT_FALSE(broken([](DynamicsParameters& p) { p.friction.coulomb_smoothing_rad_s = 0.0; }));
  EXPECT_FALSE(broken([](DynamicsParameters& p) { p.gravity_m_s2[2] = std::nan(""); }));
}

}  // namespace
}  // namespace needle::robot
