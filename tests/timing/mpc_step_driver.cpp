// Timing-budget driver: the tracking MPC alone (all 7 joints) under callgrind. Runs the oracle's
// three scenarios (step, breathing, near-limit) with the stored states and references, warm-
// started along each run as in the controller; every mpc.step() is one measured region
// (tests/timing/instruction_budget.hpp) and run_callgrind_budget.sh gates the worst one.
// Loading the 4 MB oracle file happens before the first region and is not measured.
// Usage: mpc_step_driver [stride = 1]  (every stride-th stored step; the warm start still sees
// the previous solved step, so stride > 1 only shortens a manual run)
#include <cstdio>
#include <cstdlib>

#include "firmware/mpc/tracking_mpc.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"
#include "tests/timing/instruction_budget.hpp"

int main(int argc, char** argv) {
  using namespace needle::mpc;
  const long stride = argc > 1 ? std::atol(argv[1]) : 1;
  const test::OracleData& data = test::oracle();
  if (data.scenarios.size() != 3 || stride < 1) {
    std::fprintf(stderr, "mpc_step_driver: oracle data missing\n");
    return 2;
  }
  int worst_iterations = 0, not_converged = 0;
  long steps = 0;
  for (const test::OracleScenario& sc : data.scenarios) {
    TrackingMpc mpc;
    for (std::size_t s = 0; s < sc.steps.size(); s += static_cast<std::size_t>(stride)) {
      const test::OracleStep& st = sc.steps[s];
      needle::timing::begin_region();
      const MpcStep out = mpc.step(st.x, st.xr, st.ur);
      needle::timing::end_region();
      worst_iterations = out.max_newton_iterations > worst_iterations ? out.max_newton_iterations : worst_iterations;
      not_converged += out.status != SolveStatus::kConverged;
      ++steps;
    }
  }
  std::printf("mpc_step_driver: %ld steps, worst Newton iterations %d, %d not converged\n", steps, worst_iterations,
              not_converged);
  return not_converged == 0 ? 0 : 1;
}
