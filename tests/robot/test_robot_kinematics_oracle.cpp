// Forward kinematics, ZYX angles and both Jacobians against KDL (tests/data/lbr_kdl_oracle.json).
#include <gtest/gtest.h>

#include <algorithm>

#include "firmware/robot/kinematics.hpp"
#include "tests/robot/robot_test_helpers.hpp"

namespace needle::robot {
namespace {

constexpr double kOracleTolerance = 1e-9;

class KinematicsOracle : public ::testing::Test {
 protected:
  void SetUp() override {
    oracle_ = needle::test::load_json("lbr_kdl_oracle.json");
    ASSERT_TRUE(oracle_.is_object());
    ASSERT_EQ(oracle_["configs"].size(), 3u);
  }
  nlohmann::json oracle_;
};

TEST_F(KinematicsOracle, FlangePoseMatchesKdl) {
  for (const auto& config : oracle_["configs"]) {
    SCOPED_TRACE(config["name"].get<std::string>());
    const JointVector q = test::joint_vector(config["q"]);
    const Pose flange = flange_pose(q);
    const Eigen::Vector3d expected_position = needle::test::to_vector(config["flange_position"]);
    const Eigen::Matrix3d expected_rotation = test::fixed_matrix<3, 3>(config["flange_rotation"]);
    EXPECT_LT(test::max_abs(flange.position_m - expected_position), kOracleTolerance);
    EXPECT_LT(test::max_abs(flange.rotation - expected_rotation), kOracleTolerance);
    // tool_pose with the identity tool is the flange.
    const Pose tool = tool_pose(q, identity_pose());
    EXPECT_LT(test::max_abs(tool.position_m - expected_position), kOracleTolerance);
    EXPECT_LT(test::max_abs(tool.rotation - expected_rotation), kOracleTolerance);
  }
}

TEST_F(KinematicsOracle, EulerZyxMatchesKdlUpToTheWrap) {
  for (const auto& config : oracle_["configs"]) {
    SCOPED_TRACE(config["name"].get<std::string>());
    const Eigen::Vector3d abc =
        euler_zyx_abc_rad(flange_pose(test::joint_vector(config["q"])).rotation);
    const Eigen::Vector3d expected = needle::test::to_vector(config["euler_zyx_ABC"]);
    // C2 sits at A = C = pi where the sign of a rounding-level zero picks +pi or -pi.
    for (int k = 0; k < 3; ++k)
      EXPECT_LT(std::abs(test::angle_difference(abc(k), expected(k))), kOracleTolerance);
  }
}

TEST_F(KinematicsOracle, GeometricJacobianMatchesKdl) {
  for (const auto& config : oracle_["configs"]) {
    SCOPED_TRACE(config["name"].get<std::string>());
    const Jacobian j = geometric_jacobian(test::joint_vector(config["q"]), identity_pose());
    EXPECT_LT(test::max_abs(j - test::fixed_matrix<6, 7>(config["jacobian_geometric"])),
              kOracleTolerance);
  }
}

TEST_F(KinematicsOracle, AnalyticZyxJacobianMatchesKdl) {
  for (const auto& config : oracle_["configs"]) {
    SCOPED_TRACE(config["name"].get<std::string>());
    const Jacobian j = analytic_jacobian_zyx(test::joint_vector(config["q"]), identity_pose());
    EXPECT_LT(test::max_abs(j - test::fixed_matrix<6, 7>(config["jacobian_analytic_zyx"])),
              kOracleTolerance);
  }
}

TEST_F(KinematicsOracle, ManipulabilityMatchesKdl) {
  for (const auto& config : oracle_["configs"]) {
    SCOPED_TRACE(config["name"].get<std::string>());
    const Jacobian j = geometric_jacobian(test::joint_vector(config["q"]), identity_pose());
    const double det = (j * j.transpose()).determinant();
    EXPECT_NEAR(std::sqrt(std::max(det, 0.0)), config["manipulability"].get<double>(), 1e-9);
  }
}

}  // namespace
}  // namespace needle::robot
