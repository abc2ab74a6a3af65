// Input validation of the reference generation and the path window.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "firmware/clik/path_window.hpp"
#include "tests/clik/clik_scenario.hpp"

namespace needle::clik {
namespace {

struct Fixture : ::testing::Test {
  PathWindow window;
  PredictedTargetMotion motion;
  HorizonReference reference;
  HorizonDiagnostics diagnostics;
  ClikParameters p = scenario::parameters();
  void SetUp() override {
    scenario::fill_window(0.0, window);
    scenario::fill_motion(0.0, motion);
    reference.q_rad.setConstant(-7.0);
    reference.qd_rad_s.setConstant(-7.0);
    reference.qdd_rad_s2.setConstant(-7.0);
  }
  bool reference_untouched() const {
    return (reference.q_rad.array() == -7.0).all() && (reference.qd_rad_s.array() == -7.0).all() &&
           (reference.qdd_rad_s2.array() == -7.0).all();
  }
  ClikStatus run(const robot::JointVector& q0) {
    return generate_horizon(p, q0, window, motion, reference, diagnostics);
  }
};

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

TEST_F(Fixture, ValidInputIsAccepted) {
  EXPECT_EQ(run(scenario::entry_q_rad()), ClikStatus::kOk);
  EXPECT_FALSE(reference_untouched());
}

TEST_F(Fixture, NanInThePredictionIsRejected) {
  motion.rate(17, 4) = kNan;
  EXPECT_EQ(run(scenario::entry_q_rad()), ClikStatus::kInvalidInput);
  EXPECT_TRUE(reference_untouched());
}

TEST_F(Fixture, ImplausiblePredictionIsRejected) {
  motion.mean(3, 2) = 0.2;  // 20 cm: no breathing motion
  EXPECT_EQ(run(scenario::entry_q_rad()), ClikStatus::kInvalidInput);
  EXPECT_TRUE(reference_untouched());
}

TEST_F(Fixture, BadPathSamplesAreRejected) {
  window[5].q_rad(3) = kNan;
  EXPECT_EQ(run(scenario::entry_q_rad()), ClikStatus::kInvalidInput);
  scenario::fill_window(0.0, window);
  window[30].q_rad(1) = 2.2;  // beyond A2's 120 deg
  EXPECT_EQ(run(scenario::entry_q_rad()), ClikStatus::kInvalidInput);
  scenario::fill_window(0.0, window);
  window[9].tool_rotation(0, 0) += 1e-3;  // not a rotation
  EXPECT_EQ(run(scenario::entry_q_rad()), ClikStatus::kInvalidInput);
  EXPECT_TRUE(reference_untouched());
}

TEST_F(Fixture, StartOutsideTheLimitsOrNanIsRejected) {
  robot::JointVector q = scenario::entry_q_rad();
  q(6) = 3.1;  // A7 limit is 175 deg = 3.054 rad
  EXPECT_EQ(run(q), ClikStatus::kInvalidInput);
  q(6) = kNan;
  EXPECT_EQ(run(q), ClikStatus::kInvalidInput);
  EXPECT_TRUE(reference_untouched());
  HorizonGenerator generator(p);
  EXPECT_FALSE(generator.reset(q));
  EXPECT_EQ(generator.generate(window, motion, reference, diagnostics), ClikStatus::kNotStarted);
}

TEST_F(Fixture, UnstableGainIsRejected) {
  p.position_gain_1_s = 2.0 / kSamplePeriod_s;  // K Ts = 2: the Heun step's stability bound
  EXPECT_FALSE(is_valid(p));
  EXPECT_EQ(run(scenario::entry_q_rad()), ClikStatus::kInvalidInput);
  p = scenario::parameters();
  p.max_damping = 0.0;
  EXPECT_FALSE(is_valid(p));
  EXPECT_TRUE(is_valid(scenario::parameters()));
}

TEST(ClikPathWindow, HoldsTheLastSampleAtRestPastTheEnd) {
  PathWindow source;
  scenario::fill_window(0.0, source);
  for (PathSample& s : source) s.qd_rad_s.setConstant(0.01);
  PathWindow window;
  ASSERT_TRUE(fill_path_window(source.data(), 10, 4, window));
  EXPECT_EQ(window[0].tool_position_m, source[4].tool_position_m);
  EXPECT_EQ(window[5].tool_position_m, source[9].tool_position_m);
  EXPECT_EQ(window[5].qd_rad_s, source[9].qd_rad_s);
  EXPECT_EQ(window[6].tool_position_m, source[9].tool_position_m);
  EXPECT_TRUE(window[6].qd_rad_s.isZero());
  EXPECT_TRUE(window[30].tool_velocity_m_s.isZero());
  EXPECT_FALSE(fill_path_window(source.data(), 10, 10, window));
  EXPECT_FALSE(fill_path_window(nullptr, 10, 0, window));
}

}  // namespace
}  // namespace needle::clik
