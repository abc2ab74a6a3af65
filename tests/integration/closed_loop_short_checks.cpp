#include "tests/integration/closed_loop_short_checks.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "tests/support/alloc_counter.hpp"
#include "tests/support/default_insertion.hpp"

namespace needle::runner::test {

SetupOptions short_insertion_options() { return needle::test::default_insertion(2.0, 0.2); }

nlohmann::json run_short_insertion(
    RunSetup& setup, const std::string& out_name, std::size_t& allocations,
    std::function<void(const control::Telemetry&, const CycleContext&)> on_cycle) {
  LoopOptions loop;
  loop.bus = Bus::kInProcess;
  loop.lockstep = true;
  loop.duration_s = 16.0;
  loop.out_dir = (std::filesystem::temp_directory_path() / out_name).string();
  std::filesystem::create_directories(loop.out_dir);
  loop.progress = false;
  std::unique_ptr<needle::test::AllocationGuard> guard;
  allocations = 0;
  loop.before_step = [&] { guard = std::make_unique<needle::test::AllocationGuard>(); };
  loop.after_step = [&] {
    allocations += guard->count();
    guard.reset();
  };
  if (on_cycle) loop.on_cycle = std::move(on_cycle);
  return run_closed_loop(setup, loop);
}

void expect_short_insertion_accepted(const nlohmann::json& s) {
  EXPECT_GT(s["tip_error_vs_truth_mm"]["samples"].get<int>(), 1000) << "insertion never started";
  EXPECT_EQ(s["supervisor_final_state"], "hold");
  EXPECT_EQ(s["supervisor_final_reason"], "insertion_complete");
  EXPECT_EQ(s["constraint_violations"].get<int>(), 0);
  EXPECT_EQ(s["frames_lost"].get<int>(), 0);
  EXPECT_LE(s["tip_error_vs_reference_mm"]["max"].get<double>(), 0.1);
  EXPECT_LE(s["tip_error_vs_reference_deg"]["max"].get<double>(), 0.01);
  EXPECT_LE(s["tip_error_vs_truth_mm"]["rms"].get<double>(), 0.25);
  EXPECT_LE(s["tip_error_vs_truth_mm"]["max"].get<double>(), 1.0);
  EXPECT_LE(s["tip_error_vs_truth_deg"]["max"].get<double>(), 0.1);
}

void expect_close_to_host_figures(const nlohmann::json& s, const std::string& what, bool print) {
  std::ifstream host_file(std::string(NEEDLE_TEST_DATA_DIR) + "/closed_loop_short_host.json");
  ASSERT_TRUE(host_file) << "tests/data/closed_loop_short_host.json missing";
  const nlohmann::json host = nlohmann::json::parse(host_file)["figures"];
  for (const char* key :
       {"tip_error_vs_reference_mm", "tip_error_vs_truth_mm", "tip_error_vs_truth_deg"}) {
    for (const char* stat : {"rms", "max"}) {
      const double here = s[key][stat].get<double>();
      const double there = host[key][stat].get<double>();
      const double unit_floor = std::string(key).find("deg") != std::string::npos ? 5e-4 : 5e-3;
      if (print) {
        std::printf("  %s %s: %s %.6g, host (tests/data) %.6g\n", key, stat, what.c_str(), here,
                    there);
      }
      EXPECT_NEAR(here, there, 0.1 * there + unit_floor) << key << " " << stat << " vs the host's";
    }
  }
}

}  // namespace needle::runner::test
