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

#include <cstddef>
#include <cstdio>

#include "firmware/mpc/generated/mpc_constants.hpp"
#include "tests/integration/closed_loop_short_checks.hpp"

namespace needle::runner {
namespace {

TEST(ClosedLoopFastGradient, InProcessBusInsertionMeetsTheDefaultSolversFigures) {
  SetupOptions o = test::short_insertion_options();
  o.mpc_solver = mpc::MpcSolver::kFastGradient;
  RunSetup setup;
  make_setup(o, setup);
  ASSERT_EQ(setup.controller.mpc_solver, mpc::MpcSolver::kFastGradient);
  int solved_cycles = 0, certified_count_cycles = 0, rows_violated_cycles = 0,
      rows_violated_reasons = 0;
  auto on_cycle = [&](const control::Telemetry& tel, const CycleContext&) {
    if (tel.mpc_status == mpc::SolveStatus::kInvalidInput) return;
    ++solved_cycles;
    // The worst joint's count: joint 5's box needs the most steps.
    certified_count_cycles += tel.mpc_iterations == mpc::generated::kFgmCertifiedIterationsMax;
    rows_violated_cycles += tel.mpc_status == mpc::SolveStatus::kStateRowsViolated;
    rows_violated_reasons += tel.reason == control::Reason::kMpcStateRowsViolated;
  };
  std::size_t allocations = 0;
  const nlohmann::json s =
      test::run_short_insertion(setup, "needle_it_fast_gradient", allocations, on_cycle);
  SCOPED_TRACE(s.dump(1));
  std::printf(
      "fast-gradient closed loop: %d MPC cycles, controller step median %.0f us / p99 %.0f us "
      "(wall clock, this run)\n",
      solved_cycles, s["cycle_compute_us"]["median"].get<double>(),
      s["cycle_compute_us"]["p99"].get<double>());
  EXPECT_EQ(allocations, 0u) << "step() allocated";
  EXPECT_GT(solved_cycles, 3000);
  EXPECT_EQ(certified_count_cycles, solved_cycles) << "an MPC step did not run the certified count";
  EXPECT_EQ(s["mpc_iterations_max"].get<int>(), mpc::generated::kFgmCertifiedIterationsMax);
  EXPECT_EQ(rows_violated_cycles, 0);
  EXPECT_EQ(rows_violated_reasons, 0);
  test::expect_short_insertion_accepted(s);
  // Close to the default solver's figures of this run on the host.
  test::expect_close_to_host_figures(s, "fast gradient", true);
}

}  // namespace
}  // namespace needle::runner
