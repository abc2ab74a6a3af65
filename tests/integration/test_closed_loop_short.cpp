// The closed loop over the in-process CAN bus (the same frames as on vcan0: CANopen master and
// the simulator's CiA 402 drive and tracker nodes on their own thread), lockstep, a short
// insertion: run on the host and, cross-built, under qemu-aarch64: it must reach the same
// accuracy as on the host. The GP hyperparameters come from tests/data (the fit is tested in
// tests/gp). The host's figures of this very run are in tests/data/closed_loop_short_host.json
// (recorded with the command in that file); on aarch64 the figures must agree with them to
// within the rounding differences of another FPU (FMA contraction), here 10 % + 5 um.
#include <gtest/gtest.h>

#include <cstddef>

#include "tests/integration/closed_loop_short_checks.hpp"

namespace needle::runner {
namespace {

TEST(ClosedLoopShort, InProcessBusInsertionMeetsTheFiguresAndMatchesTheHost) {
  RunSetup setup;
  make_setup(test::short_insertion_options(), setup);
  std::size_t allocations = 0;
  const nlohmann::json s = test::run_short_insertion(setup, "needle_it_short", allocations);
  SCOPED_TRACE(s.dump(1));
  EXPECT_EQ(allocations, 0u) << "step() allocated";
  test::expect_short_insertion_accepted(s);
  test::expect_close_to_host_figures(s, "this run", false);
}

}  // namespace
}  // namespace needle::runner
