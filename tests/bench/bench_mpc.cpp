// Solve time of the tracking MPC per control step (all 7 joints, warm-started along the closed
// loop), for the oracle's step and breathing scenarios (references from the same formulas).
// Reports mean / p99 / max per step; compare with DAQP measured on this machine (issue 4).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "firmware/mpc/tracking_mpc.hpp"

namespace {

using namespace needle::mpc;
constexpr double kTs = 0.005;
constexpr double kPi = 3.14159265358979323846;

void reference(bool breathing, const JointState& x0, int step, ReferenceStates& xr, ReferenceInputs& ur) {
  const double amplitude[7] = {0.01, 0.02, 0.01, 0.03, 0.01, 0.02, 0.01};
  const double w = 2.0 * kPi / 4.0;
  xr.setZero();
  ur.setZero();
  for (int i = 0; i <= kHorizon; ++i) {
    const double t = (step + i) * kTs;
    for (int j = 0; j < 7; ++j) {
      if (breathing) {
        xr(i, j) = x0(j) + amplitude[j] * std::sin(w * t);
        xr(i, 7 + j) = amplitude[j] * w * std::cos(w * t);
        if (i < kHorizon) ur(i, j) = -amplitude[j] * w * w * std::sin(w * t);
      } else {
        xr(i, j) = x0(j) + (step + i < 200 ? 0.3 : 0.0);
      }
    }
  }
}

void closed_loop(benchmark::State& state, bool breathing) {
  std::vector<double> samples_us;
  for (auto _ : state) {
    TrackingMpc mpc;
    JointState x = JointState::Zero();
    const double q0[7] = {0, 0.5, 0, -1.2, 0, 0.8, 0};
    for (int j = 0; j < 7; ++j) x(j) = q0[j];
    const JointState x0 = x;
    ReferenceStates xr;
    ReferenceInputs ur;
    for (int k = 0; k < 400; ++k) {
      reference(breathing, x0, k, xr, ur);
      const auto start = std::chrono::steady_clock::now();
      const MpcStep out = mpc.step(x, xr, ur);
      const auto stop = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(out);
      samples_us.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
      for (int j = 0; j < 7; ++j) {
        x(j) += kTs * x(7 + j) + 0.5 * kTs * kTs * out.input(j);
        x(7 + j) += kTs * out.input(j);
      }
    }
  }
  std::sort(samples_us.begin(), samples_us.end());
  double sum = 0.0;
  for (double s : samples_us) sum += s;
  state.counters["mean_us"] = sum / static_cast<double>(samples_us.size());
  state.counters["p99_us"] = samples_us[static_cast<std::size_t>(0.99 * static_cast<double>(samples_us.size() - 1))];
  state.counters["max_us"] = samples_us.back();
}

void BM_MpcStepScenario(benchmark::State& state) { closed_loop(state, false); }
void BM_MpcBreathingScenario(benchmark::State& state) { closed_loop(state, true); }
BENCHMARK(BM_MpcStepScenario)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK(BM_MpcBreathingScenario)->Unit(benchmark::kMillisecond)->Iterations(20);

}  // namespace

BENCHMARK_MAIN();
