// RNE, M(q), C(q, qd) qd and g(q) against KDL (tests/data/lbr_kdl_oracle.json), and the gravity
// torques of the other public parameter sets against KDL on their own URDF chains.
#include <gtest/gtest.h>

#include "firmware/robot/dynamics.hpp"
#include "tests/robot/robot_test_helpers.hpp"

namespace needle::robot {
namespace {

constexpr double kOracleTolerance = 1e-9;

class DynamicsOracle : public ::testing::Test {
 protected:
  void SetUp() override {
    oracle_ = needle::test::load_json("lbr_kdl_oracle.json");
    ASSERT_TRUE(oracle_.is_object());
    ASSERT_EQ(oracle_["configs"].size(), 3u);
    ASSERT_EQ(test::max_abs(needle::test::to_vector(oracle_["gravity"]) -
                            Eigen::Vector3d(0.0, 0.0, -9.81)),
              0.0);
  }
  nlohmann::json oracle_;
};

TEST_F(DynamicsOracle, Med7RigidBodyTermsMatchKdl) {
  const DynamicsParameters& med7 = med7_cad_parameters();
  for (const auto& config : oracle_["configs"]) {
    SCOPED_TRACE(config["name"].get<std::string>());
    const JointVector q = test::joint_vector(config["q"]);
    const JointVector qd = test::joint_vector(config["qd"]);
    const JointVector qdd = test::joint_vector(config["qdd"]);
    EXPECT_LT(
        test::max_abs(inverse_dynamics(med7, q, qd, qdd) - test::joint_vector(config["tau_rne"])),
        kOracleTolerance);
    EXPECT_LT(test::max_abs(mass_matrix(med7, q) - test::fixed_matrix<7, 7>(config["mass_matrix"])),
              kOracleTolerance);
    EXPECT_LT(test::max_abs(coriolis_times_qd(med7, q, qd) -
                            test::joint_vector(config["coriolis_times_qd"])),
              kOracleTolerance);
    EXPECT_LT(test::max_abs(gravity_torque(med7, q) - test::joint_vector(config["gravity_torque"])),
              kOracleTolerance);
    EXPECT_LT(
        test::max_abs(bias_torque(med7, q, qd) - test::joint_vector(config["coriolis_times_qd"]) -
                      test::joint_vector(config["gravity_torque"])),
        kOracleTolerance);
  }
}

TEST_F(DynamicsOracle, OtherParameterSetsGravityMatchesKdl) {
  struct Case {
    const char* oracle_name;
    const DynamicsParameters& parameters;
  };
  const Case cases[] = {{"IIWA7_iiwa_stack", iiwa7_parameters()},
                        {"IIWA7_lbr_stack", iiwa7_lbr_stack_parameters()}};
  for (const auto& config : oracle_["configs"]) {
    const JointVector q = test::joint_vector(config["q"]);
    for (const Case& c : cases) {
      SCOPED_TRACE(config["name"].get<std::string>() + " " + c.oracle_name);
      const JointVector expected =
          test::joint_vector(config["gravity_torque_other_models"][c.oracle_name]);
      EXPECT_LT(test::max_abs(gravity_torque(c.parameters, q) - expected), kOracleTolerance);
    }
  }
}

// The simulator's truth must differ from the controller's model noticeably (DESIGN.md: ~20 % on
// A2): otherwise the closed loop is never tested against a model error.
TEST_F(DynamicsOracle, TruthAndModelDifferOnShoulderGravity) {
  const JointVector q = test::joint_vector(oracle_["configs"][1]["q"]);
  const double model = gravity_torque(med7_cad_parameters(), q)(1);
  const double truth = gravity_torque(iiwa7_parameters(), q)(1);
  EXPECT_GT(std::abs(truth - model) / std::abs(model), 0.10);
}

}  // namespace
}  // namespace needle::robot
