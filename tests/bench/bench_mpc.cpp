// Solve time of the tracking MPC per control step (all 7 joints: forming the QPs and solving),
// measured on the oracle's three closed loops (step, breathing, near-limit; states from the plant
// driven by the MPC, references from the scenario formulas). Per step, the warm start the
// controller would have is copied and the step is timed kRepetitions times; the step's figure is
// the minimum of those, and mean / p99 / max are taken over the 400 steps. Same-run baselines on
// the same states, each warm-started from its own previous step:
//  - "unconstrained": -H^-1 f per joint, clipped to the input box (a lower bound on any solver's
//    work; ignores the state rows),
//  - "fgm": the controller's fast-gradient solver (TrackingMpc with MpcSolver::kFastGradient,
//    solve_joint_fgm in firmware/mpc/fast_gradient.hpp): the generated a-priori count per joint on
//    the input box, the state rows checked afterwards (what an a-priori-certified first-order
//    solver costs here), minimum of kFgmRepetitions.
// The label prints the exact solvers' figures measured elsewhere (DAQP, qpOASES) as a dated
// reference, not as figures of this binary. The machine is shared: compare
// rows of one run.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "firmware/mpc/horizon_model.hpp"
#include "firmware/mpc/tracking_mpc.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"

namespace {

using namespace needle::mpc;
using needle::kJoints;
constexpr double kTs = needle::kSamplePeriod_s;
constexpr int kSteps = 400;
constexpr int kRepetitions = 20;
constexpr int kFgmRepetitions = 3;

enum class Method { kMpc, kUnconstrained, kFgm };

// Dated reference figures (same QPs, 7 joints x N = 30, other runs), us per 7-joint step, mean /
// p99 / max: DAQP v0.9.1 (11e0fd8, hot-started workspace per joint, primal_tol 1e-9) measured
// 2026-12-25 next to this project at 78ba543 in one process by a harness outside the project
// (firmware/mpc/README.md, Benchmark); qpOASES from the 2026-12-16 table (at d1a9663).
const char* reference(const std::string& scenario) {
  if (scenario == "S1_step")
    return "reference, not this run (firmware/mpc/README.md, Benchmark): 2026-12-25 DAQP 18.9 / "
           "32.5 / 534 with the project at 78ba543 8.29 / 16.4 / 247 us; 2026-12-16 qpOASES 65.4 "
           "/ 107 / 2601 us";
  if (scenario == "S2_breathing")
    return "reference, not this run (firmware/mpc/README.md, Benchmark): 2026-12-25 DAQP 9.99 / "
           "10.0 / 10.1 with the project at 78ba543 4.06 / 4.10 / 4.11 us; 2026-12-16 qpOASES "
           "31.7 / 32.7 / 33.3 us";
  return "reference, not this run (firmware/mpc/README.md, Benchmark): 2026-12-25 DAQP 12.9 / "
         "36.6 / 66.8 with the project at 78ba543 6.24 / 26.1 / 87.8 us; 2026-12-16 qpOASES "
         "41.2 / 136 / 468 us";
}

// One control step of the unconstrained baseline: input u_0 of each joint.
class UnconstrainedBaseline {
 public:
  JointInput step(const JointState& x, const ReferenceStates& xr, const ReferenceInputs& ur) {
    JointInput u;
    const Eigen::Map<const Eigen::Matrix<double, kHorizon, kHorizon, Eigen::RowMajor>> h_inverse(
        generated::kHessianInverse);
    for (int j = 0; j < kJoints; ++j) {
      const JointProblem p =
          build_joint_problem(j, x(j), x(kJoints + j), xr.col(j), xr.col(kJoints + j), ur.col(j));
      HorizonInputs f;
      needle::mpc::detail::linear_term(p, f);
      u(j) = (-(h_inverse * f)).cwiseMax(-p.input_limit).cwiseMin(p.input_limit)(0);
    }
    return u;
  }
};

// The fast-gradient solver as the controller runs it (its own warm start).
class FastGradientBaseline {
 public:
  FastGradientBaseline() { mpc_.set_solver(MpcSolver::kFastGradient); }
  JointInput step(const JointState& x, const ReferenceStates& xr, const ReferenceInputs& ur) {
    return mpc_.step(x, xr, ur).input;
  }

 private:
  TrackingMpc mpc_;
};

double elapsed_us(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
      .count();
}

void closed_loop(benchmark::State& state, const char* scenario_name, Method method) {
  const needle::mpc::test::OracleData& data = needle::mpc::test::oracle();
  const needle::mpc::test::OracleScenario* sc = nullptr;
  for (const auto& s : data.scenarios)
    if (s.name == scenario_name) sc = &s;
  if (sc == nullptr) {
    state.SkipWithError("oracle scenario missing");
    return;
  }
  const int repetitions = method == Method::kFgm ? kFgmRepetitions : kRepetitions;
  std::vector<double> step_us;
  double cost = 0.0;
  int worst_iterations = 0;
  for (auto _ : state) {
    step_us.clear();
    TrackingMpc mpc;  // drives the plant (its closed loop is the oracle's, test_mpc_closed_loop)
    UnconstrainedBaseline baseline;
    FastGradientBaseline fgm;
    JointState x = sc->x0;
    ReferenceStates xr;
    ReferenceInputs ur;
    cost = 0.0;
    for (int k = 0; k < kSteps; ++k) {
      needle::mpc::test::scenario_reference(sc->name, sc->x0, k, xr, ur);
      double best_us = INFINITY;
      for (int r = 0; r < repetitions; ++r) {
        if (method == Method::kMpc) {
          TrackingMpc trial = mpc;  // the warm start of this step, copied outside the timed region
          const auto start = std::chrono::steady_clock::now();
          const MpcStep out = trial.step(x, xr, ur);
          benchmark::DoNotOptimize(out);
          best_us = std::min(best_us, elapsed_us(start));
        } else if (method == Method::kFgm) {
          FastGradientBaseline trial = fgm;
          const auto start = std::chrono::steady_clock::now();
          const JointInput u = trial.step(x, xr, ur);
          benchmark::DoNotOptimize(u);
          best_us = std::min(best_us, elapsed_us(start));
        } else {
          UnconstrainedBaseline trial = baseline;
          const auto start = std::chrono::steady_clock::now();
          const JointInput u = trial.step(x, xr, ur);
          benchmark::DoNotOptimize(u);
          best_us = std::min(best_us, elapsed_us(start));
        }
      }
      step_us.push_back(best_us);
      if (method == Method::kFgm) fgm.step(x, xr, ur);  // advance the FGM's own warm start
      const MpcStep out = mpc.step(x, xr, ur);
      worst_iterations = std::max(worst_iterations, out.max_newton_iterations);
      for (int j = 0; j < kJoints; ++j) {
        const double eq = x(j) - xr(0, j), eqd = x(kJoints + j) - xr(0, kJoints + j),
                     eu = out.input(j) - ur(0, j);
        cost += 1e6 * eq * eq + 2e-3 * eqd * eqd + 2e-3 * eu * eu;
        x(j) += kTs * x(kJoints + j) + 0.5 * kTs * kTs * out.input(j);
        x(kJoints + j) += kTs * out.input(j);
      }
    }
  }
  std::vector<double> sorted = step_us;
  std::sort(sorted.begin(), sorted.end());
  double sum = 0.0;
  for (double s : sorted) sum += s;
  const std::size_t p99 =
      static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(sorted.size()))) - 1;
  state.counters["mean_us"] = sum / static_cast<double>(sorted.size());
  state.counters["p99_us"] = sorted[p99];
  state.counters["max_us"] = sorted.back();
  if (method == Method::kMpc) {
    state.counters["Jcl_rel"] = (cost - sc->closed_loop_cost) / sc->closed_loop_cost;
    state.counters["newton_max"] = worst_iterations;
    state.SetLabel(reference(sc->name));
  }
}

void BM_MpcStep(benchmark::State& s) { closed_loop(s, "S1_step", Method::kMpc); }
void BM_MpcBreathing(benchmark::State& s) { closed_loop(s, "S2_breathing", Method::kMpc); }
void BM_MpcNearLimit(benchmark::State& s) { closed_loop(s, "S3_near_limit", Method::kMpc); }
void BM_UnconstrainedStep(benchmark::State& s) {
  closed_loop(s, "S1_step", Method::kUnconstrained);
}
void BM_UnconstrainedBreathing(benchmark::State& s) {
  closed_loop(s, "S2_breathing", Method::kUnconstrained);
}
void BM_UnconstrainedNearLimit(benchmark::State& s) {
  closed_loop(s, "S3_near_limit", Method::kUnconstrained);
}
void BM_FgmStep(benchmark::State& s) { closed_loop(s, "S1_step", Method::kFgm); }
void BM_FgmBreathing(benchmark::State& s) { closed_loop(s, "S2_breathing", Method::kFgm); }
void BM_FgmNearLimit(benchmark::State& s) { closed_loop(s, "S3_near_limit", Method::kFgm); }
BENCHMARK(BM_MpcStep)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_MpcBreathing)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_MpcNearLimit)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_UnconstrainedStep)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_UnconstrainedBreathing)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_UnconstrainedNearLimit)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FgmStep)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FgmBreathing)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FgmNearLimit)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
