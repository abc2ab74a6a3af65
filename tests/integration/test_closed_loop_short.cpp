// The closed loop over the in-process CAN bus (the same frames as on vcan0: CANopen master and
// the simulator's CiA 402 drive and tracker nodes on their own thread), lockstep, a short
// insertion: run on the host and, cross-built, under qemu-aarch64: it must reach the same
// accuracy as on the host. The GP hyperparameters come from tests/data (the fit is tested in
// tests/gp). The host's figures of this very run are in tests/data/closed_loop_short_host.json
// (recorded with the command in that file); on aarch64 the figures must agree with them to
// within the rounding differences of another FPU (FMA contraction), here 10 % + 5 um.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>

#include "sim_host/runner/closed_loop.hpp"
#include "tests/support/alloc_counter.hpp"

namespace needle::runner {
namespace {

TEST(ClosedLoopShort, InProcessBusInsertionMeetsTheFiguresAndMatchesTheHost) {
  SetupOptions o;
  o.scenario_file = std::string(NEEDLE_SOURCE_DIR) + "/sim_host/sim/scenarios/default.json";
  o.gp_parameters_file =
      std::string(NEEDLE_TEST_DATA_DIR) + "/closed_loop_gp_parameters_phase_clock.json";
  o.approach_duration_s = 2.0;
  o.dwell_at_entry_s = 0.2;
  o.insertion_speed_m_s = 0.02;  // 10 cm in ~5 s
  RunSetup setup;
  make_setup(o, setup);
  LoopOptions loop;
  loop.bus = Bus::kInProcess;
  loop.lockstep = true;
  loop.duration_s = 16.0;  // ~6.3 s window fill, ~2.2 s approach, ~5.5 s insertion, hold
  loop.out_dir = (std::filesystem::temp_directory_path() / "needle_it_short").string();
  std::filesystem::create_directories(loop.out_dir);
  loop.progress = false;
  std::unique_ptr<test::AllocationGuard> guard;
  std::size_t allocations = 0;
  loop.before_step = [&] { guard = std::make_unique<test::AllocationGuard>(); };
  loop.after_step = [&] {
    allocations += guard->count();
    guard.reset();
  };
  const nlohmann::json s = run_closed_loop(setup, loop);
  SCOPED_TRACE(s.dump(1));
  EXPECT_EQ(allocations, 0u) << "step() allocated";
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

  std::ifstream host_file(std::string(NEEDLE_TEST_DATA_DIR) + "/closed_loop_short_host.json");
  ASSERT_TRUE(host_file) << "tests/data/closed_loop_short_host.json missing";
  const nlohmann::json host = nlohmann::json::parse(host_file)["figures"];
  for (const char* key :
       {"tip_error_vs_reference_mm", "tip_error_vs_truth_mm", "tip_error_vs_truth_deg"}) {
    for (const char* stat : {"rms", "max"}) {
      const double here = s[key][stat].get<double>();
      const double there = host[key][stat].get<double>();
      const double unit_floor = std::string(key).find("deg") != std::string::npos ? 5e-4 : 5e-3;
      EXPECT_NEAR(here, there, 0.1 * there + unit_floor) << key << " " << stat << " vs the host's";
    }
  }
}

}  // namespace
}  // namespace needle::runner
