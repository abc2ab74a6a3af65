// Joint limits against DESIGN.md (tests/data/lbr_med7_limits_design.json) and the checks.
#include <gtest/gtest.h>

#include "firmware/robot/joint_limits.hpp"
#include "tests/robot/robot_test_helpers.hpp"

namespace needle::robot {
namespace {

TEST(JointLimits, MatchTheDesignTable) {
  const nlohmann::json design = needle::test::load_json("lbr_med7_limits_design.json");
  ASSERT_TRUE(design.is_object());
  constexpr double deg = kPi / 180.0;
  const JointLimits& limits = lbr_med7_limits();
  EXPECT_LT(test::max_abs(limits.position_rad - test::joint_vector(design["position_deg"]) * deg),
            1e-15);
  EXPECT_LT(
      test::max_abs(limits.velocity_rad_s - test::joint_vector(design["velocity_deg_s"]) * deg),
      1e-15);
  EXPECT_LT(test::max_abs(limits.torque_Nm - test::joint_vector(design["torque_Nm"])), 1e-15);
  EXPECT_LT(
      test::max_abs(limits.acceleration_rad_s2 - test::joint_vector(design["acceleration_rad_s2"])),
      1e-15);
}

TEST(JointLimits, ChecksReportTheFirstOffendingJoint) {
  const JointLimits& limits = lbr_med7_limits();
  EXPECT_TRUE(check_position(limits, JointVector::Zero()).ok());
  EXPECT_TRUE(check_position(limits, limits.position_rad).ok());  // the limit itself is allowed
  EXPECT_TRUE(check_velocity(limits, -limits.velocity_rad_s).ok());

  // A state held on its limit sits up to the MPC's row tolerance beyond it: accepted; more is not.
  JointVector q_held = limits.position_rad;
  q_held(2) += 0.5 * kStateCheckSlack;
  EXPECT_TRUE(check_position(limits, q_held).ok());
  EXPECT_TRUE(check_velocity(limits, limits.velocity_rad_s.array() + 0.5 * kStateCheckSlack).ok());
  EXPECT_FALSE(check_velocity(limits, limits.velocity_rad_s.array() + 2 * kStateCheckSlack).ok());

  JointVector q = JointVector::Zero();
  q(3) = limits.position_rad(3) + 2 * kStateCheckSlack;
  q(5) = -limits.position_rad(5) - 1.0;
  JointCheckResult r = check_position(limits, q);
  EXPECT_EQ(r.status, JointCheck::kOutOfRange);
  EXPECT_EQ(r.joint, 3);

  JointVector qdd = JointVector::Zero();
  qdd(6) = -limits.acceleration_rad_s2(6) * 1.01;
  r = check_acceleration(limits, qdd);
  EXPECT_EQ(r.status, JointCheck::kOutOfRange);
  EXPECT_EQ(r.joint, 6);

  JointVector tau = JointVector::Zero();
  tau(0) = 177.0;
  EXPECT_EQ(check_torque(limits, tau).joint, 0);
}

TEST(JointLimits, NonFiniteValuesNeverPass) {
  const JointLimits& limits = lbr_med7_limits();
  JointVector qd = JointVector::Zero();
  qd(1) = std::nan("");
  qd(4) = 100.0;  // out of range, but the NaN is reported first
  const JointCheckResult r = check_velocity(limits, qd);
  EXPECT_EQ(r.status, JointCheck::kNotFinite);
  EXPECT_EQ(r.joint, 1);
  qd(1) = -INFINITY;
  EXPECT_EQ(check_velocity(limits, qd).status, JointCheck::kNotFinite);
}

TEST(JointLimits, ClampSaturatesAndDropsNaN) {
  const JointVector limit = lbr_med7_limits().torque_Nm;
  JointVector tau;
  tau << 500.0, -500.0, 10.0, std::nan(""), -110.0, 39.0, INFINITY;
  const JointVector clamped = clamp_symmetric(tau, limit);
  EXPECT_EQ(clamped(0), limit(0));
  EXPECT_EQ(clamped(1), -limit(1));
  EXPECT_EQ(clamped(2), 10.0);
  EXPECT_EQ(clamped(3), 0.0);
  EXPECT_EQ(clamped(4), -110.0);
  EXPECT_EQ(clamped(5), 39.0);
  EXPECT_EQ(clamped(6), 0.0);
  EXPECT_TRUE(check_torque(lbr_med7_limits(), clamped).ok());
}

}  // namespace
}  // namespace needle::robot
