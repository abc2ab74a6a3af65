// One full horizon (31 points) of CLIK reference generation, next to its building blocks and a
// baseline (7x7 matrix-vector product) measured in the same run.
#include <benchmark/benchmark.h>

#include "firmware/clik/damped_least_squares.hpp"
#include "firmware/clik/target_motion.hpp"
#include "tests/clik/clik_scenario.hpp"

namespace {

using namespace needle::clik;

void BM_Baseline_JointMatrixTimesVector(benchmark::State& state) {
  const needle::robot::JointMatrix m = needle::robot::JointMatrix::Random();
  const needle::robot::JointVector v = needle::robot::JointVector::Random();
  for (auto _ : state) benchmark::DoNotOptimize(needle::robot::JointVector(m * v));
}
BENCHMARK(BM_Baseline_JointMatrixTimesVector);

void BM_ToolKinematics(benchmark::State& state) {
  const needle::robot::JointVector q = scenario::entry_q_rad();
  for (auto _ : state)
    benchmark::DoNotOptimize(needle::robot::tool_kinematics(q, scenario::needle_tool()));
}
BENCHMARK(BM_ToolKinematics);

void BM_DampedLeastSquares(benchmark::State& state) {
  const needle::robot::Jacobian j =
      needle::robot::geometric_jacobian(scenario::entry_q_rad(), scenario::needle_tool());
  const CartesianVector r = CartesianVector::Constant(0.01);
  const needle::robot::JointVector z = needle::robot::JointVector::Constant(0.01);
  for (auto _ : state) benchmark::DoNotOptimize(solve_damped_least_squares(j, r, z, 0.04, 0.04));
}
BENCHMARK(BM_DampedLeastSquares);

void BM_ClikFullHorizon(benchmark::State& state) {
  static PathWindow window;
  static PredictedTargetMotion motion;
  static HorizonReference reference;
  HorizonDiagnostics diagnostics;
  scenario::fill_window(0.0, window);
  scenario::fill_motion(0.0, motion);
  const ClikParameters p = scenario::parameters();
  const needle::robot::JointVector q0 = scenario::entry_q_rad();
  for (auto _ : state) {
    benchmark::DoNotOptimize(generate_horizon(p, q0, window, motion, reference, diagnostics));
    benchmark::ClobberMemory();
  }
  state.counters["points"] = needle::kHorizonPoints;
}
BENCHMARK(BM_ClikFullHorizon)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
