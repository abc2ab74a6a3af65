// Scenario files: the default file says what the issue asks for, and bad input is an error that
// names the file and the key.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "firmware/robot/rotation.hpp"
#include "sim_host/sim/scenario.hpp"

#ifndef NEEDLE_DEFAULT_SCENARIO
#error "NEEDLE_DEFAULT_SCENARIO must name sim_host/sim/scenarios/default.json"
#endif

namespace needle::sim {
namespace {

constexpr double kDeg = robot::kPi / 180.0;

TEST(SimScenario, DefaultFileIsTheIssuesScenario) {
  const Scenario s = load_scenario(NEEDLE_DEFAULT_SCENARIO);
  EXPECT_EQ(s.parameter_set, ParameterSet::kIiwa7)
      << "truth differs from the controller's Med 7 model";
  EXPECT_EQ(s.motion, MotionSource::kBreathing);
  EXPECT_EQ(s.breathing.amplitude_mm[0], 10.0) << "10 mm cranio-caudal";
  EXPECT_LT(std::fabs(s.breathing.amplitude_mm[1]), 10.0);
  EXPECT_LT(std::fabs(s.breathing.amplitude_mm[2]), 10.0);
  EXPECT_EQ(s.breathing.period_s, 4.0);
  EXPECT_GT(s.breathing.period_variation, 0.0);
  EXPECT_GT(s.breathing.amplitude_variation, 0.0);
  EXPECT_EQ(s.breathing.angle_amplitude_deg[1], 0.5);
  EXPECT_EQ(s.tracker.rate_hz, 60.0);
  EXPECT_EQ(s.tracker.latency_s, 0.015);
  EXPECT_NEAR(s.tracker.noise_sd_m, 1e-4, 1e-15);
  EXPECT_EQ(s.tracker.dropout_probability, 0.03);
  ASSERT_EQ(s.tracker.occlusions.size(), 1u);
  EXPECT_EQ(s.tracker.occlusions[0].duration_s, 0.3);
  EXPECT_EQ(s.sync_period_s, kSamplePeriod_s);
  EXPECT_NEAR(s.goal.position_m.x(), 0.60, 1e-15);
  // The needle axis of codegen/path/default_intervention.json: (-0.139, 0, -0.990).
  const Eigen::Vector3d z = s.goal.rotation.col(2);
  EXPECT_NEAR(z.x(), -0.139, 1e-3);
  EXPECT_NEAR(z.z(), -0.990, 1e-3);
  // The motion it describes: peak-to-peak ~10 mm on x.
  const codegen::Trace motion = scenario_motion(s);
  double lo = 1e9, hi = -1e9;
  for (const auto& p : motion.position_mm) {
    lo = std::min(lo, p[0]);
    hi = std::max(hi, p[0]);
  }
  EXPECT_NEAR(hi - lo, 10.0, 2.0);
  EXPECT_GE(motion.t_s.back(), s.duration_s);
}

std::string minimal(const std::string& extra = "") {
  return R"({"format": "needle-sim-scenario", "version": 1)" + extra + "}";
}

void expect_error(const std::string& text, const std::string& needle) {
  try {
    parse_scenario(text, "test.json");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test.json"), std::string::npos) << e.what();
  }
}

TEST(SimScenario, MinimalFileTakesTheDefaults) {
  const Scenario s = parse_scenario(minimal(), "test.json");
  EXPECT_EQ(s.tracker.latency_s, 0.015);
  EXPECT_EQ(s.plant.integration_step_s, 0.0005);
  EXPECT_TRUE(s.friction);
}

TEST(SimScenario, BadInputIsAnErrorNamingTheKey) {
  expect_error("{ not json", "not valid JSON");
  expect_error(R"({"format": "other", "version": 1})", "format");
  expect_error(R"({"format": "needle-sim-scenario", "version": 2})", "version");
  expect_error(minimal(R"(, "tracker": {"latency_s": "15 ms"})"),
               "tracker.latency_s: expected a number");
  expect_error(minimal(R"(, "tracker": {"latency_s": -0.01})"), "tracker.latency_s");
  expect_error(minimal(R"(, "tracker": {"dropout_probabilty": 0.03})"),
               "tracker.dropout_probabilty: unknown key");
  expect_error(minimal(R"(, "tracker": {"occlusions": [{"start_s": 1.0}]})"),
               "tracker.occlusions[0]");
  expect_error(minimal(R"(, "plant": {"integration_step_s": 0.005})"), "plant.integration_step_s");
  expect_error(minimal(R"(, "plant": {"parameter_set": "ur5"})"), "plant.parameter_set");
  expect_error(minimal(R"(, "plant": {"initial_q_deg": [0, 0, 0]})"), "plant.initial_q_deg");
  expect_error(minimal(R"(, "plant": {"encoder_counts_per_rev": 1.5})"),
               "plant.encoder_counts_per_rev");
  expect_error(minimal(R"(, "goal": {"position_m": [0, 0, "a"]})"), "goal.position_m[2]");
  expect_error(minimal(R"(, "motion": {"source": "trace"})"), "motion.trace_file: required");
  expect_error(minimal(R"(, "motion": {"period_s": 0.1})"), "motion.period_s");
  expect_error(minimal(R"(, "faults": [{"kind": "explode"}])"), "faults[0].kind");
  expect_error(minimal(R"(, "faults": [{"kind": "delay", "id": "0x181"}])"),
               "faults[0].delay_s: required");
  expect_error(minimal(R"(, "faults": [{"kind": "drop", "id": "0xZZ"}])"), "faults[0].id");
  expect_error(minimal(R"(, "faults": [{"kind": "drive_fault", "node": 9}])"), "faults[0].node");
  expect_error(minimal(R"(, "durration_s": 10)"), "durration_s: unknown key");
}

// The SYNC period is the controller's Ts (firmware/common/dimensions.hpp): a file that says
// otherwise is refused, whether the value is in range or not; repeating Ts is accepted.
TEST(SimScenario, SyncPeriodOtherThanTheControllersTsIsRefused) {
  expect_error(minimal(R"(, "sync_period_s": 0.004)"),
               "sync_period_s: 0.004 s differs from the controller's Ts");
  expect_error(minimal(R"(, "sync_period_s": 0.01)"), "kSamplePeriod_s = 0.005 s");
  expect_error(minimal(R"(, "sync_period_s": 1.0)"), "sync_period_s: 1 is out of range");
  EXPECT_EQ(parse_scenario(minimal(R"(, "sync_period_s": 0.005)"), "test.json").sync_period_s,
            kSamplePeriod_s);
  EXPECT_EQ(parse_scenario(minimal(), "test.json").sync_period_s, kSamplePeriod_s);
}

// Initial joint angles are checked against each joint's own limit (A2: 120 deg, A7: 175 deg).
TEST(SimScenario, InitialJointAnglesBeyondTheJointLimitsAreRefused) {
  expect_error(minimal(R"(, "plant": {"initial_q_deg": [0, 121, 0, 0, 0, 0, 0]})"),
               "plant.initial_q_deg[1]: 121 deg is beyond the joint limit +-120 deg");
  expect_error(minimal(R"(, "plant": {"initial_q_deg": [0, 0, 0, 0, 0, 0, -176]})"),
               "plant.initial_q_deg[6]");
  const Scenario s = parse_scenario(
      minimal(R"(, "plant": {"initial_q_deg": [170, -120, 0, 120, 0, 0, 175]})"), "t.json");
  EXPECT_EQ(s.initial_q_deg[6], 175.0);
}

TEST(SimScenario, FaultsAreRead) {
  const Scenario s = parse_scenario(minimal(R"(, "faults": [
      {"kind": "drop", "id": "0x181", "probability": 0.5, "start_s": 1, "end_s": 2,
       "direction": "send"},
      {"kind": "corrupt", "id": 513, "byte": 2, "xor": "0x40", "max_count": 3},
      {"kind": "drive_fault", "node": 3, "at_s": 4.5, "emcy_code": "0x5530"},
      {"kind": "silence_node", "node": 16, "at_s": 1, "until_s": 2}])"),
                                    "test.json");
  ASSERT_EQ(s.frame_faults.size(), 2u);
  EXPECT_EQ(s.frame_faults[0].id, 0x181u);
  EXPECT_EQ(s.frame_faults[0].mask, 0x7FFu);
  EXPECT_EQ(s.frame_faults[0].direction, FaultDirection::kSend);
  EXPECT_EQ(s.frame_faults[0].max_count, -1);
  EXPECT_EQ(s.frame_faults[1].id, 513u);
  EXPECT_EQ(s.frame_faults[1].corrupt_xor, 0x40);
  EXPECT_EQ(s.frame_faults[1].max_count, 3);
  ASSERT_EQ(s.timed_faults.size(), 2u);
  EXPECT_EQ(s.timed_faults[0].kind, TimedFault::Kind::kDriveFault);
  EXPECT_EQ(s.timed_faults[0].emcy_code, 0x5530);
  EXPECT_EQ(s.timed_faults[1].until_s, 2.0);
}

TEST(SimScenario, TrackerFaultsAndSpoofingAreReadWithEveryKeyChecked) {
  const Scenario s = parse_scenario(minimal(R"(, "tracker": {"faults": [
      {"kind": "outlier", "start_s": 10, "duration_s": 3, "magnitude_mm": 5, "probability": 0.2},
      {"kind": "offset", "start_s": 11, "duration_s": 2, "magnitude_mm": 20,
       "direction": [0, 1, 0]},
      {"kind": "frozen", "start_s": 12, "duration_s": 1},
      {"kind": "time_backwards", "start_s": 13, "duration_s": 0.4, "time_step_s": 0.5},
      {"kind": "cough", "start_s": 14, "duration_s": 0.5, "rise_s": 0.3, "magnitude_mm": 15,
       "direction": [0, 0, 1]}]},
      "faults": [{"kind": "spoof_feedback", "node": 4, "at_s": 10, "until_s": 11,
       "offset_rad": 0.002}])"),
                                    "test.json");
  ASSERT_EQ(s.tracker.faults.size(), 5u);
  EXPECT_EQ(s.tracker.faults[0].kind, TrackerFault::Kind::kOutlier);
  EXPECT_EQ(s.tracker.faults[0].probability, 0.2);
  EXPECT_EQ(s.tracker.faults[1].direction[1], 1.0);
  EXPECT_EQ(s.tracker.faults[2].kind, TrackerFault::Kind::kFrozen);
  EXPECT_EQ(s.tracker.faults[3].time_step_s, 0.5);
  EXPECT_EQ(s.tracker.faults[4].rise_s, 0.3);
  ASSERT_EQ(s.timed_faults.size(), 1u);
  EXPECT_EQ(s.timed_faults[0].kind, TimedFault::Kind::kSpoofFeedback);
  EXPECT_EQ(s.timed_faults[0].offset_rad, 0.002);
  EXPECT_EQ(s.timed_faults[0].until_s, 11.0);

  expect_error(
      minimal(R"(, "tracker": {"faults": [{"kind": "glitch", "start_s": 1, "duration_s": 1}]})"),
      "tracker.faults[0].kind");
  expect_error(minimal(R"(, "tracker": {"faults": [{"kind": "frozen", "start_s": 1}]})"),
               "needs start_s and duration_s");
  // A key of another kind is unknown for this one (no silent default).
  expect_error(minimal(R"(, "tracker": {"faults": [{"kind": "frozen", )"
                       R"("start_s": 1, "duration_s": 1, "magnitude_mm": 5}]})"),
               "tracker.faults[0].magnitude_mm: unknown key");
  expect_error(minimal(R"(, "tracker": {"faults": [{"kind": "offset", )"
                       R"("start_s": 1, "duration_s": 1, "direction": [0, 0, 0]}]})"),
               "tracker.faults[0].direction");
  expect_error(minimal(R"(, "tracker": {"faults": [{"kind": "outlier", )"
                       R"("start_s": 1, "duration_s": 1, "probability": 1.5}]})"),
               "tracker.faults[0].probability");
  expect_error(minimal(R"(, "tracker": {"faults": [{"kind": "cough", )"
                       R"("start_s": 1, "duration_s": 0.2, "rise_s": 0.3}]})"),
               "tracker.faults[0].rise_s");
  expect_error(minimal(R"(, "faults": [{"kind": "spoof_feedback", "node": 16, "at_s": 1}])"),
               "faults[0].node");
  expect_error(minimal(R"(, "faults": [{"kind": "emcy", "node": 2, "offset_rad": 0.1}])"),
               "faults[0].offset_rad: unknown key");
}

TEST(SimScenario, TraceReplayIsRelativeToTheFileAndItsFirstRow) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "needle_sim_scenario_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream t(dir / "motion.csv");
    t << "# "
         "recorded\nt_s,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n0,100,200,300,0,0,179.5\n1,101,200,300,0,"
         "0,-179.5\n";
    std::ofstream j(dir / "s.json");
    j << minimal(R"(, "motion": {"source": "trace", "trace_file": "motion.csv"})");
  }
  const Scenario s = load_scenario((dir / "s.json").string());
  const codegen::Trace m = scenario_motion(s);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_NEAR(m.position_mm[1][0], 1.0, 1e-12);
  EXPECT_NEAR(m.position_mm[1][1], 0.0, 1e-12);
  // C from 179.5 to -179.5 deg: a 1 deg rotation about x, not 359 deg.
  const auto& abc = m.abc_deg[1];
  const Eigen::Matrix3d r =
      robot::rotation_from_euler_zyx_abc(Eigen::Vector3d(abc[0], abc[1], abc[2]) * kDeg);
  EXPECT_NEAR(Eigen::AngleAxisd(r).angle(), 1.0 * kDeg, 1e-12);
  // A missing trace file is an error naming the key.
  {
    std::ofstream j(dir / "bad.json");
    j << minimal(R"(, "motion": {"source": "trace", "trace_file": "nowhere.csv"})");
  }
  const Scenario bad = load_scenario((dir / "bad.json").string());
  try {
    scenario_motion(bad);
    ADD_FAILURE() << "missing trace accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("motion.trace_file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_scenario((dir / "absent.json").string()), ScenarioError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace needle::sim
