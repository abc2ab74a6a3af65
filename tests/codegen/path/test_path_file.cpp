// Intervention and path files: the default intervention in codegen/path, a write/read round
// trip, and rejection of edited, truncated and wrong-version files.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "codegen/path/path_file.hpp"
#include "tests/clik/clik_test_helpers.hpp"

namespace needle::path {
namespace {

std::string temp_file(const char* name) { return ::testing::TempDir() + name; }

TEST(PathFile, DefaultInterventionFileParsesAndMatchesTheTestScenario) {
  InterventionFile file;
  std::string error;
  ASSERT_TRUE(read_intervention_file(NEEDLE_DEFAULT_INTERVENTION_FILE, file, error)) << error;
  const Intervention expected = clik::test::default_intervention();
  EXPECT_EQ(file.intervention.goal_tip_position_m, expected.goal_tip_position_m);
  EXPECT_EQ(file.intervention.needle_axis, expected.needle_axis);
  EXPECT_LE((file.intervention.home_q_rad - expected.home_q_rad).norm(), 1e-15);
  EXPECT_LE((file.intervention.flange_to_tip.position_m - expected.flange_to_tip.position_m).norm(),
            1e-15);
  EXPECT_FALSE(file.intervention.needle_roll_rad.has_value());
  EXPECT_DOUBLE_EQ(file.intervention.insertion_depth_m, 0.10);
}

TEST(PathFile, RoundTripKeepsEverySample) {
  const PlannedPath& path = clik::test::default_path();
  const std::string name = temp_file("clik_round_trip_path.json");
  std::string error;
  ASSERT_TRUE(write_path_file(name, path, PlannerMargins{}, error)) << error;
  PlannedPath loaded;
  PlannerMargins margins;
  ASSERT_TRUE(read_path_file(name, loaded, margins, error)) << error;
  ASSERT_EQ(loaded.samples.size(), path.samples.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < path.samples.size(); ++i) {
    const clik::PathSample& a = path.samples[i];
    const clik::PathSample& b = loaded.samples[i];
    EXPECT_EQ(a.q_rad, b.q_rad);
    EXPECT_EQ(a.qd_rad_s, b.qd_rad_s);
    EXPECT_EQ(a.qdd_rad_s2, b.qdd_rad_s2);
    EXPECT_EQ(a.tool_position_m, b.tool_position_m);
    worst = std::max(worst,
                     (a.tool_rotation - b.tool_rotation).cwiseAbs().maxCoeff());  // via quaternion
    EXPECT_EQ(path.phases[i], loaded.phases[i]);
  }
  EXPECT_LE(worst, 1e-15 * 10);
  EXPECT_EQ(loaded.goal_position_m, path.goal_position_m);
  EXPECT_DOUBLE_EQ(loaded.report.min_singular_value, path.report.min_singular_value);
  std::remove(name.c_str());
}

TEST(PathFile, EditedTruncatedOrWrongVersionFilesAreRejected) {
  const PlannedPath& path = clik::test::default_path();
  const nlohmann::json document = path_to_json(path, PlannerMargins{});
  PlannedPath loaded;
  PlannerMargins margins;
  std::string error;
  ASSERT_TRUE(path_from_json(document, loaded, margins, error)) << error;

  nlohmann::json edited = document;
  edited["payload"]["samples"]["q_rad"][100][3] = 0.5;
  EXPECT_FALSE(path_from_json(edited, loaded, margins, error));
  std::printf("edited: %s\n", error.c_str());

  nlohmann::json version = document;
  version["version"] = 2;
  EXPECT_FALSE(path_from_json(version, loaded, margins, error));
  std::printf("version: %s\n", error.c_str());

  const std::string name = temp_file("clik_truncated_path.json");
  {
    const std::string text = document.dump();
    std::ofstream out(name);
    out << text.substr(0, text.size() / 2);
  }
  EXPECT_FALSE(read_path_file(name, loaded, margins, error));
  std::printf("truncated: %s\n", error.c_str());
  std::remove(name.c_str());
}

}  // namespace
}  // namespace needle::path
