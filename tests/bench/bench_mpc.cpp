// Solve time of the tracking MPC per control step (all 7 joints, warm-started along the closed
// loop), for the oracle's step and breathing scenarios (states from the plant, references from
// the scenario formulas, the exact solver's closed-loop cost J_cl from the oracle file), with two
// baselines in the same run:
//  - "unconstrained": -H^-1 f per joint, clipped to the input box (a lower bound on any solver's
//    work; ignores the state rows, so its closed loop is not admissible),
//  - "fgm": the certified fast gradient method on the input box (firmware/mpc/fast_gradient.hpp)
//    with the generated a-priori count per joint, warm-started from the shifted previous solution
//    (ignores the state rows; what an a-priori-certified first-order solver costs here).
// Reports mean / p99 / max per step and the closed-loop cost relative to the oracle's J_cl; the
// label repeats the DAQP / qpOASES anchors measured on this machine (issue 4). The machine
// drifts by up to 1.6x between runs: compare rows of one run.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "firmware/mpc/fast_gradient.hpp"
#include "firmware/mpc/horizon_model.hpp"
#include "firmware/mpc/tracking_mpc.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"

namespace {

using namespace needle::mpc;
using needle::kJoints;
constexpr double kTs = 0.005;
constexpr int kSteps = 400;

enum class Method { kMpc, kUnconstrained, kFgm };

const char* anchor(const std::string& scenario) {
  return scenario == "S1_step" ? "DAQP warm 23-38 us mean / 57-122 us p99; qpOASES 64-103 / 129-214"
                               : "DAQP warm 19-23 us mean / 47-55 us p99";
}

// One control step of a baseline: input u_0 of each joint, the joints' horizons kept as warm start.
class Baseline {
 public:
  explicit Baseline(Method m) : method_(m) {}
  JointInput step(const JointState& x, const ReferenceStates& xr, const ReferenceInputs& ur) {
    JointInput u;
    const Eigen::Map<const Eigen::Matrix<double, kHorizon, kHorizon, Eigen::RowMajor>> h_inverse(
        generated::kHessianInverse);
    for (int j = 0; j < kJoints; ++j) {
      const JointProblem p = build_joint_problem(j, x(j), x(kJoints + j), xr.col(j), xr.col(kJoints + j), ur.col(j));
      HorizonRows rows;
      HorizonInputs f;
      needle::mpc::detail::objective_gradient(p, HorizonInputs::Zero(), rows, f);
      HorizonInputs& w = warm_[static_cast<std::size_t>(j)];
      if (method_ == Method::kUnconstrained) {
        w = (-(h_inverse * f)).cwiseMax(-p.input_limit).cwiseMin(p.input_limit);
      } else {
        FgmResult r;
        HorizonInputs start = w;
        if (!started_) start = (-(h_inverse * f)).cwiseMax(-p.input_limit).cwiseMin(p.input_limit);
        solve_box_qp_fgm(p, start, generated::kFgmCertifiedIterations[j], r);
        w.head<kHorizon - 1>() = r.inputs.tail<kHorizon - 1>();
        w(kHorizon - 1) = r.inputs(kHorizon - 1);
        u(j) = r.inputs(0);
        continue;
      }
      u(j) = w(0);
    }
    started_ = true;
    return u;
  }

 private:
  Method method_;
  bool started_ = false;
  std::array<HorizonInputs, kJoints> warm_{};
};

void closed_loop(benchmark::State& state, const char* scenario_name, Method method) {
  const needle::mpc::test::OracleData& data = needle::mpc::test::oracle();
  const needle::mpc::test::OracleScenario* sc = nullptr;
  for (const auto& s : data.scenarios)
    if (s.name == scenario_name) sc = &s;
  if (sc == nullptr) {
    state.SkipWithError("oracle scenario missing");
    return;
  }
  std::vector<double> samples_us;
  samples_us.reserve(static_cast<std::size_t>(kSteps) * static_cast<std::size_t>(state.max_iterations));
  double cost = 0.0;
  int worst_iterations = 0;
  for (auto _ : state) {
    TrackingMpc mpc;
    Baseline baseline(method);
    JointState x = sc->x0;
    ReferenceStates xr;
    ReferenceInputs ur;
    cost = 0.0;
    for (int k = 0; k < kSteps; ++k) {
      needle::mpc::test::scenario_reference(sc->name, sc->x0, k, xr, ur);
      JointInput u;
      const auto start = std::chrono::steady_clock::now();
      if (method == Method::kMpc) {
        const MpcStep out = mpc.step(x, xr, ur);
        u = out.input;
        worst_iterations = std::max(worst_iterations, out.max_newton_iterations);
      } else {
        u = baseline.step(x, xr, ur);
      }
      benchmark::DoNotOptimize(u);
      const auto stop = std::chrono::steady_clock::now();
      samples_us.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
      for (int j = 0; j < kJoints; ++j) {
        const double eq = x(j) - xr(0, j), eqd = x(kJoints + j) - xr(0, kJoints + j), eu = u(j) - ur(0, j);
        cost += 1e6 * eq * eq + 2e-3 * eqd * eqd + 2e-3 * eu * eu;
        x(j) += kTs * x(kJoints + j) + 0.5 * kTs * kTs * u(j);
        x(kJoints + j) += kTs * u(j);
      }
    }
  }
  std::sort(samples_us.begin(), samples_us.end());
  double sum = 0.0;
  for (double s : samples_us) sum += s;
  state.counters["mean_us"] = sum / static_cast<double>(samples_us.size());
  state.counters["p99_us"] = samples_us[static_cast<std::size_t>(0.99 * static_cast<double>(samples_us.size() - 1))];
  state.counters["max_us"] = samples_us.back();
  state.counters["Jcl_rel"] = (cost - sc->closed_loop_cost) / sc->closed_loop_cost;
  if (method == Method::kMpc) state.counters["newton_max"] = worst_iterations;
  state.SetLabel(anchor(sc->name));
}

void BM_MpcStepScenario(benchmark::State& s) { closed_loop(s, "S1_step", Method::kMpc); }
void BM_MpcBreathingScenario(benchmark::State& s) { closed_loop(s, "S2_breathing", Method::kMpc); }
void BM_UnconstrainedStepScenario(benchmark::State& s) { closed_loop(s, "S1_step", Method::kUnconstrained); }
void BM_UnconstrainedBreathingScenario(benchmark::State& s) { closed_loop(s, "S2_breathing", Method::kUnconstrained); }
void BM_FgmStepScenario(benchmark::State& s) { closed_loop(s, "S1_step", Method::kFgm); }
void BM_FgmBreathingScenario(benchmark::State& s) { closed_loop(s, "S2_breathing", Method::kFgm); }
BENCHMARK(BM_MpcStepScenario)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK(BM_MpcBreathingScenario)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK(BM_UnconstrainedStepScenario)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK(BM_UnconstrainedBreathingScenario)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK(BM_FgmStepScenario)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_FgmBreathingScenario)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
