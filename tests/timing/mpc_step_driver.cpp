// Timing-budget driver: the tracking MPC alone (all 7 joints) under callgrind. Runs the oracle's
// three scenarios (step, breathing, near-limit) with the stored states and references, warm-
// started along each run as in the controller; every mpc.step() is one measured region
// (tests/timing/instruction_budget.hpp) and run_callgrind_budget.sh gates the worst one.
// Loading the 4 MB oracle file happens before the first region and is not measured.
// Usage: mpc_step_driver [stride = 1] [newton|fast-gradient]  (every stride-th stored step; the
// warm start still sees the previous solved step, so stride > 1 only shortens a manual run; the
// solver as ControllerConfig::mpc_solver selects it, default newton. The fast-gradient solver's
// kStateRowsViolated (near-limit scenario) is counted, not a failure.)
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "firmware/mpc/tracking_mpc.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"
#include "tests/timing/instruction_budget.hpp"

int main(int argc, char** argv) {
  using namespace needle::mpc;
  const long stride = argc > 1 ? std::atol(argv[1]) : 1;
  const bool fast_gradient = argc > 2 && std::strcmp(argv[2], "fast-gradient") == 0;
  const test::OracleData& data = test::oracle();
  if (data.scenarios.size() != 3 || stride < 1 ||
      (argc > 2 && !fast_gradient && std::strcmp(argv[2], "newton") != 0)) {
    std::fprintf(stderr,
                 "mpc_step_driver: oracle data missing, or usage: mpc_step_driver [stride] "
                 "[newton|fast-gradient]\n");
    return 2;
  }
  int worst_iterations = 0, not_converged = 0, rows_violated = 0;
  long steps = 0;
  for (const test::OracleScenario& sc : data.scenarios) {
    TrackingMpc mpc;
    mpc.set_solver(fast_gradient ? MpcSolver::kFastGradient : MpcSolver::kNewton);
    for (std::size_t s = 0; s < sc.steps.size(); s += static_cast<std::size_t>(stride)) {
      const test::OracleStep& st = sc.steps[s];
      needle::timing::begin_region();
      const MpcStep out = mpc.step(st.x, st.xr, st.ur);
      needle::timing::end_region();
      worst_iterations = out.max_newton_iterations > worst_iterations ? out.max_newton_iterations
                                                                      : worst_iterations;
      const bool rows_left = fast_gradient && out.status == SolveStatus::kStateRowsViolated;
      rows_violated += rows_left;
      not_converged += out.status != SolveStatus::kConverged && !rows_left;
      ++steps;
    }
  }
  std::printf(
      "mpc_step_driver (%s): %ld steps, worst iterations %d, %d not converged, %d with a state row "
      "left\n",
      fast_gradient ? "fast-gradient" : "newton", steps, worst_iterations, not_converged,
      rows_violated);
  return not_converged == 0 ? 0 : 1;
}
