// The rigid-body plant against the robot model's inverse dynamics (its own parameter set, rotor
// inertia and friction as the plant uses them), energy conservation without friction, brakes,
// torque saturation, encoder quantisation, and the KDL oracle's gravity torque of the truth set.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "firmware/robot/dynamics.hpp"
#include "firmware/robot/joint_limits.hpp"
#include "sim_host/sim/rigid_body_plant.hpp"
#include "tests/support/test_data.hpp"

namespace needle::sim {
namespace {

using robot::JointVector;

JointVector deg(std::initializer_list<double> values) {
  JointVector v;
  int i = 0;
  for (double x : values) v(i++) = x * robot::kPi / 180.0;
  return v;
}

void release_all(RigidBodyPlant& p) {
  for (int j = 0; j < kJoints; ++j) p.set_brake(j, false);
}

robot::DynamicsParameters without_friction(const robot::DynamicsParameters& p) {
  robot::DynamicsParameters out = p;
  out.friction.viscous_Nm_s_rad.fill(0.0);
  out.friction.coulomb_Nm.fill(0.0);
  return out;
}

TEST(SimRigidBodyPlant, EveryStepAgreesWithInverseDynamicsOfItsOwnParameters) {
  const robot::DynamicsParameters& truth = robot::iiwa7_parameters();
  RigidBodyPlant plant(truth);
  release_all(plant);
  plant.set_state({deg({10, 40, -20, -70, 15, 50, 5}), JointVector::Zero()});
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  double worst_Nm = 0.0;
  for (int step = 0; step < 200; ++step) {
    // Gravity compensation of the truth plus a random torque, so the arm moves but stays sane.
    const JointVector g = robot::gravity_torque(truth, plant.state().q_rad);
    for (int j = 0; j < kJoints; ++j) plant.apply_torque(j, g(j) + 3.0 * unit(rng));
    if (step == 100) plant.set_brake(2, true);  // a braked joint: the rest still agree
    plant.advance(0.005);
    const PlantState& s = plant.state();
    const JointVector tau =
        robot::inverse_dynamics_with_drives(truth, s.q_rad, s.qd_rad_s, plant.last_acceleration());
    for (int j = 0; j < kJoints; ++j) {
      if (plant.brake_engaged(j)) {
        EXPECT_EQ(plant.last_acceleration()(j), 0.0);
        EXPECT_EQ(s.qd_rad_s(j), 0.0);
        continue;
      }
      worst_Nm = std::max(worst_Nm, std::fabs(tau(j) - plant.applied_torque_Nm()(j)));
    }
  }
  EXPECT_LT(worst_Nm, 1e-9)
      << "RNE(q, qd, qdd_plant) + rotor inertia qdd + friction = applied torque";
  EXPECT_GT(plant.state().qd_rad_s.norm(), 1e-3) << "the arm did move";
  std::printf("[ measured ] worst |tau_id - tau_applied| = %.3e Nm over 200 steps\n", worst_Nm);
}

TEST(SimRigidBodyPlant, IntegratesAtTwoKilohertzInsideEachPeriod) {
  RigidBodyPlant plant(robot::iiwa7_parameters());
  plant.advance(0.005);
  EXPECT_EQ(plant.substeps(), 10u) << "0.5 ms substeps";
  RigidBodyPlantConfig too_coarse;
  too_coarse.integration_step_s = 0.002;
  EXPECT_THROW(RigidBodyPlant(robot::iiwa7_parameters(), too_coarse), std::invalid_argument)
      << "< 1 kHz refused";
}

TEST(SimRigidBodyPlant, ConservesEnergyWithoutFrictionOverTenSeconds) {
  const robot::DynamicsParameters frictionless = without_friction(robot::iiwa7_parameters());
  RigidBodyPlant plant(frictionless);
  release_all(plant);
  // Free motion under gravity (no motor torque) from a tilted pose with some initial speed.
  plant.set_state({deg({0, 40, 0, -60, 0, 45, 0}), deg({10, 0, -20, 15, 30, 0, -40})});
  const double e0 = plant.total_energy_J();
  // Independent of the plant's own bookkeeping: the model's energies plus the rotors' 1/2 J qd^2.
  auto energy = [&](const PlantState& s) {
    double rotor = 0.0;
    for (int j = 0; j < kJoints; ++j)
      rotor += 0.5 * frictionless.rotor_inertia_kg_m2[static_cast<std::size_t>(j)] * s.qd_rad_s(j) *
               s.qd_rad_s(j);
    return robot::kinetic_energy_J(frictionless, s.q_rad, s.qd_rad_s) + rotor +
           robot::potential_energy_J(frictionless, s.q_rad);
  };
  EXPECT_NEAR(energy(plant.state()), e0, 1e-12 * std::fabs(e0) + 1e-12);
  double worst_J = 0.0, max_speed = 0.0;
  for (int step = 0; step < 2000; ++step) {
    plant.advance(0.005);
    if (step % 10 == 9)
      worst_J = std::max(worst_J, std::fabs(energy(plant.state()) - e0));  // every 50 ms
    max_speed = std::max(max_speed, plant.state().qd_rad_s.cwiseAbs().maxCoeff());
  }
  const double kinetic_scale = 0.5 * max_speed * max_speed;  // J per unit inertia at the top speed
  std::printf(
      "[ measured ] energy drift over 10 s at h = 0.5 ms: %.3e J (E0 = %.3f J, peak joint speed "
      "%.2f rad/s)\n",
      worst_J, e0, max_speed);
  EXPECT_GT(max_speed, 1.0) << "the arm fell and swung (a real test, not a resting arm)";
  EXPECT_LT(worst_J, 1e-6) << "stated tolerance: 1 uJ over 10 s at 0.5 ms RK4 (scale "
                           << kinetic_scale << ")";
}

TEST(SimRigidBodyPlant, FrictionDissipatesEnergy) {
  RigidBodyPlant plant(robot::iiwa7_parameters());
  release_all(plant);
  plant.set_state({deg({0, 40, 0, -60, 0, 45, 0}), JointVector::Zero()});
  double previous = plant.total_energy_J();
  for (int step = 0; step < 200; ++step) {
    plant.advance(0.005);
    const double e = plant.total_energy_J();
    EXPECT_LE(e, previous + 1e-9) << "step " << step
                                  << ": no motor torque, friction can only take energy";
    previous = e;
  }
}

TEST(SimRigidBodyPlant, BrakesHoldTheArmAgainstGravityAndTorque) {
  RigidBodyPlant plant(robot::iiwa7_parameters());  // starts braked
  const JointVector q0 = deg({20, 60, -30, -90, 10, 70, 0});
  plant.set_state({q0, JointVector::Zero()});
  for (int j = 0; j < kJoints; ++j) plant.apply_torque(j, 5.0);
  for (int step = 0; step < 200; ++step) plant.advance(0.005);
  EXPECT_EQ(plant.state().q_rad, q0);
  EXPECT_EQ(plant.state().qd_rad_s, JointVector::Zero());
  // Engaging a brake on a moving joint stops it; the other joints go on.
  release_all(plant);
  plant.advance(0.05);
  ASSERT_GT(std::fabs(plant.state().qd_rad_s(3)), 1e-3);
  plant.set_brake(3, true);
  const double q3 = plant.state().q_rad(3);
  plant.advance(0.05);
  EXPECT_EQ(plant.state().q_rad(3), q3);
  EXPECT_EQ(plant.state().qd_rad_s(3), 0.0);
  EXPECT_NE(plant.state().qd_rad_s(1), 0.0);
}

TEST(SimRigidBodyPlant, MotorTorqueSaturatesAtTheAxisLimits) {
  RigidBodyPlant plant(robot::iiwa7_parameters());
  release_all(plant);
  for (int j = 0; j < kJoints; ++j) {
    const double limit = robot::lbr_med7::kTorqueLimit_Nm[static_cast<std::size_t>(j)];
    plant.apply_torque(j, (j % 2 ? -3.0 : 3.0) * limit);
    EXPECT_EQ(plant.applied_torque_Nm()(j), (j % 2 ? -1.0 : 1.0) * limit) << j;
    EXPECT_EQ(plant.commanded_torque_Nm()(j), (j % 2 ? -3.0 : 3.0) * limit);
  }
  EXPECT_EQ(plant.saturated_commands(), 7u);
  plant.apply_torque(6, 39.0);  // inside: untouched
  EXPECT_EQ(plant.applied_torque_Nm()(6), 39.0);
  plant.apply_torque(5, std::nan(""));
  EXPECT_EQ(plant.applied_torque_Nm()(5), 0.0) << "a NaN never reaches the motor";
  EXPECT_EQ(plant.rejected_commands(), 1u);
  // The saturated torque is what moves the arm.
  plant.advance(0.005);
  const PlantState& s = plant.state();
  const JointVector tau = robot::inverse_dynamics_with_drives(
      robot::iiwa7_parameters(), s.q_rad, s.qd_rad_s, plant.last_acceleration());
  EXPECT_LT((tau - plant.applied_torque_Nm()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(SimRigidBodyPlant, EncoderQuantisesPositionToItsCounts) {
  RigidBodyPlantConfig config;
  config.encoder_counts_per_rev = 1u << 12;  // coarse, so the steps are visible
  RigidBodyPlant plant(robot::iiwa7_parameters(), config);
  const double lsb = 2.0 * robot::kPi / 4096.0;
  JointVector q;
  q << 0.0, 0.4 * lsb, 0.6 * lsb, -0.6 * lsb, 1000.49 * lsb, 1.0, -2.0;
  plant.set_state({q, JointVector::Zero()});
  const double expected[kJoints] = {
      0.0, 0.0, lsb, -lsb, 1000.0 * lsb, std::round(1.0 / lsb) * lsb, std::round(-2.0 / lsb) * lsb};
  for (int j = 0; j < kJoints; ++j) {
    EXPECT_NEAR(plant.read(j).position_rad, expected[j], 1e-15) << j;
    EXPECT_LE(std::fabs(plant.read(j).position_rad - q(j)), 0.5 * lsb + 1e-15);
  }
  // Default resolution: 2^21 counts/rev, error <= half a count (1.5 urad) over a sweep.
  RigidBodyPlant fine(robot::iiwa7_parameters());
  const double fine_lsb = 2.0 * robot::kPi / 2097152.0;
  double worst = 0.0;
  for (int k = 0; k < 1000; ++k) {
    JointVector qk = JointVector::Constant(-2.0 + 0.004001 * k);
    fine.set_state({qk, JointVector::Zero()});
    for (int j = 0; j < kJoints; ++j) {
      const double m = fine.read(j).position_rad;
      worst = std::max(worst, std::fabs(m - qk(j)));
      EXPECT_NEAR(std::remainder(m / fine_lsb, 1.0), 0.0, 1e-6) << "a whole number of counts";
    }
  }
  EXPECT_LE(worst, 0.5 * fine_lsb + 1e-15);
}

TEST(SimRigidBodyPlant, VelocityFromEncoderIsTheCountDifference) {
  RigidBodyPlantConfig config;
  config.velocity_from_encoder = true;
  RigidBodyPlant plant(robot::iiwa7_parameters(), config);
  release_all(plant);
  plant.set_state({deg({0, 30, 0, -60, 0, 60, 0}), JointVector::Zero()});
  const double before = plant.read(1).position_rad;
  plant.advance(0.005);
  EXPECT_DOUBLE_EQ(plant.read(1).velocity_rad_s, (plant.read(1).position_rad - before) / 0.005);
}

TEST(SimRigidBodyPlantOracle, TorqueSensorsOfTheBrakedArmReadKdlGravityOfTheTruthSet) {
  // KDL (shared/oracles/lbr_kdl_oracle.py) gravity torque for the IFL-CAMP iiwa_stack iiwa 7 set,
  // which robot::iiwa7_parameters() transcribes: the braked arm's link-side torque is g(q).
  const nlohmann::json oracle = test::load_json("lbr_kdl_oracle.json");
  int checked = 0;
  for (const auto& c : oracle["configs"]) {
    const auto& other = c["gravity_torque_other_models"];
    if (!other.contains("IIWA7_iiwa_stack")) continue;
    const Eigen::VectorXd q = test::to_vector(c["q"]);
    const Eigen::VectorXd g = test::to_vector(other["IIWA7_iiwa_stack"]);
    RigidBodyPlant plant(robot::iiwa7_parameters());
    plant.set_state({JointVector(q), JointVector::Zero()});
    plant.advance(0.005);
    for (int j = 0; j < kJoints; ++j)
      EXPECT_NEAR(plant.read(j).torque_Nm, g(j), 1e-9) << c["name"] << " joint " << j;
    // Released and driven with exactly that torque, the arm stays at rest (static equilibrium).
    for (int j = 0; j < kJoints; ++j) {
      plant.set_brake(j, false);
      plant.apply_torque(j, g(j));
    }
    plant.set_state({JointVector(q), JointVector::Zero()});
    EXPECT_LT(plant.last_acceleration().cwiseAbs().maxCoeff(), 1e-8) << c["name"];
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

}  // namespace
}  // namespace needle::sim
