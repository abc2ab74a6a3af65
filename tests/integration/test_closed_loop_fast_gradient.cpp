// The closed loop of test_closed_loop_short.cpp (in-process CAN bus, lockstep, the same short
// insertion) with the controller configured to run the fast-gradient MPC solver
// (ControllerConfig::mpc_solver = kFastGradient: the a-priori certified iteration count on the
// input box, firmware/mpc/fast_gradient.hpp). It must meet the default solver's acceptance
// figures (those of test_closed_loop_short.cpp) and stay close to the default solver's own
// figures of the same run (tests/data/closed_loop_short_host.json): the FGM solution is within
// 1e-6 of the QP optimum whenever it is admissible. Every MPC step must have run the certified
// count and met the state rows (no kStateRowsViolated, never a hold for it). Host only: at ~3.6 k
// gradient steps per joint the run is ~10x the default solver's cost (too slow under qemu).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "firmware/mpc/generated/mpc_constants.hpp"
#include "sim_host/runner/closed_loop.hpp"
#include "tests/support/alloc_counter.hpp"

namespace needle::runner {
namespace {

TEST(ClosedLoopFastGradient, InProcessBusInsertionMeetsTheDefaultSolversFigures) {
  SetupOptions o;
  o.scenario_file = std::string(NEEDLE_SOURCE_DIR) + "/sim_host/sim/scenarios/default.json";
  o.gp_parameters_file =
      std::string(NEEDLE_TEST_DATA_DIR) + "/closed_loop_gp_parameters_phase_clock.json";
  o.approach_duration_s = 2.0;
  o.dwell_at_entry_s = 0.2;
  o.insertion_speed_m_s = 0.02;
  o.mpc_solver = mpc::MpcSolver::kFastGradient;
  RunSetup setup;
  make_setup(o, setup);
  ASSERT_EQ(setup.controller.mpc_solver, mpc::MpcSolver::kFastGradient);
  LoopOptions loop;
  loop.bus = Bus::kInProcess;
  loop.lockstep = true;
  loop.duration_s = 16.0;
  loop.out_dir = (std::filesystem::temp_directory_path() / "needle_it_fast_gradient").string();
  std::filesystem::create_directories(loop.out_dir);
  loop.progress = false;
  std::unique_ptr<test::AllocationGuard> guard;
  std::size_t allocations = 0;
  loop.before_step = [&] { guard = std::make_unique<test::AllocationGuard>(); };
  loop.after_step = [&] {
    allocations += guard->count();
    guard.reset();
  };
  int solved_cycles = 0, certified_count_cycles = 0, rows_violated_cycles = 0,
      rows_violated_reasons = 0;
  loop.on_cycle = [&](const control::Telemetry& tel, const CycleContext&) {
    if (tel.mpc_status == mpc::SolveStatus::kInvalidInput) return;
    ++solved_cycles;
    // The worst joint's count: joint 5's box needs the most steps.
    certified_count_cycles += tel.mpc_iterations == mpc::generated::kFgmCertifiedIterationsMax;
    rows_violated_cycles += tel.mpc_status == mpc::SolveStatus::kStateRowsViolated;
    rows_violated_reasons += tel.reason == control::Reason::kMpcStateRowsViolated;
  };
  const nlohmann::json s = run_closed_loop(setup, loop);
  SCOPED_TRACE(s.dump(1));
  std::printf(
      "fast-gradient closed loop: %d MPC cycles, controller step median %.0f us / p99 %.0f us "
      "(wall clock, "
      "this run)\n",
      solved_cycles, s["cycle_compute_us"]["median"].get<double>(),
      s["cycle_compute_us"]["p99"].get<double>());
  EXPECT_EQ(allocations, 0u) << "step() allocated";
  EXPECT_GT(solved_cycles, 3000);
  EXPECT_EQ(certified_count_cycles, solved_cycles) << "an MPC step did not run the certified count";
  EXPECT_EQ(s["mpc_iterations_max"].get<int>(), mpc::generated::kFgmCertifiedIterationsMax);
  EXPECT_EQ(rows_violated_cycles, 0);
  EXPECT_EQ(rows_violated_reasons, 0);
  // The acceptance figures of test_closed_loop_short.cpp.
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

  // Close to the default solver's figures of this run on the host.
  std::ifstream host_file(std::string(NEEDLE_TEST_DATA_DIR) + "/closed_loop_short_host.json");
  ASSERT_TRUE(host_file) << "tests/data/closed_loop_short_host.json missing";
  const nlohmann::json host = nlohmann::json::parse(host_file)["figures"];
  for (const char* key :
       {"tip_error_vs_reference_mm", "tip_error_vs_truth_mm", "tip_error_vs_truth_deg"}) {
    for (const char* stat : {"rms", "max"}) {
      const double here = s[key][stat].get<double>();
      const double there = host[key][stat].get<double>();
      const double unit_floor = std::string(key).find("deg") != std::string::npos ? 5e-4 : 5e-3;
      std::printf("  %s %s: fast gradient %.6g, default solver (tests/data) %.6g\n", key, stat,
                  here, there);
      EXPECT_NEAR(here, there, 0.1 * there + unit_floor)
          << key << " " << stat << " vs the default solver's";
    }
  }
}

}  // namespace
}  // namespace needle::runner
