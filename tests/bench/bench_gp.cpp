// GP predictor cycle, six axes, in one run against a naive baseline:
//   sliding:  add one tracker sample (pop the newest bin it joins / append / drop oldest by rank-1
//   update,
//             O(n^2)) + predict 31 points (mean, d mean/dt; latent variance at first and last).
//   naive:    the same window re-factorised from scratch each sample (build K, Eigen LLT,
//             solves) + the same predictions with a sin() and exp() per kernel entry.
// The ratio naive/sliding is printed at the end (wall clock of this run; the machine is noisy).
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "firmware/gp/motion_predictor.hpp"

namespace {
using namespace needle;
using namespace needle::gp;

constexpr double kTrackerPeriod_s = 1.0 / 60.0;

MotionPredictorConfig bench_config() {
  MotionPredictorConfig config;
  for (auto& h : config.axes) h = {30.0, 12.0, 1.3, 4.1, 0.02};
  return config;
}

Coordinates sample_at(double t) {
  Coordinates c;
  const double b = -10.0 * std::pow(std::cos(M_PI * t / 4.1), 4);
  c << b, 0.5 * b, 0.2 * b, 0.1 * std::sin(t), 0.05 * b, -0.02 * b;
  return c + Coordinates::Constant(0.05 * std::sin(977.0 * t));
}

void BM_GpCycleSliding(benchmark::State& state) {
  static MotionPredictor predictor;
  static HorizonPrediction horizon;
  predictor.configure(bench_config());
  long k = 0;
  for (; k < 600; ++k)
    predictor.add_coordinates(k * kTrackerPeriod_s, sample_at(k * kTrackerPeriod_s));
  for (auto _ : state) {
    const double t = k * kTrackerPeriod_s;
    predictor.add_coordinates(t, sample_at(t));
    predictor.predict_horizon(t + 0.015, horizon);
    benchmark::DoNotOptimize(horizon.mean(0, kHorizonPoints - 1));
    ++k;
  }
}
BENCHMARK(BM_GpCycleSliding)->Unit(benchmark::kMicrosecond);

// The two halves of the sliding cycle.
void BM_GpUpdateOnly(benchmark::State& state) {
  static MotionPredictor predictor;
  predictor.configure(bench_config());
  long k = 0;
  for (; k < 600; ++k)
    predictor.add_coordinates(k * kTrackerPeriod_s, sample_at(k * kTrackerPeriod_s));
  for (auto _ : state) {
    const double t = k * kTrackerPeriod_s;
    predictor.add_coordinates(t, sample_at(t));
    ++k;
  }
}
BENCHMARK(BM_GpUpdateOnly)->Unit(benchmark::kMicrosecond);

void BM_GpPredictOnly(benchmark::State& state) {
  static MotionPredictor predictor;
  static HorizonPrediction horizon;
  predictor.configure(bench_config());
  for (long k = 0; k < 600; ++k)
    predictor.add_coordinates(k * kTrackerPeriod_s, sample_at(k * kTrackerPeriod_s));
  for (auto _ : state) {
    predictor.predict_horizon(600 * kTrackerPeriod_s, horizon);
    benchmark::DoNotOptimize(horizon.mean(0, kHorizonPoints - 1));
  }
}
BENCHMARK(BM_GpPredictOnly)->Unit(benchmark::kMicrosecond);

// Naive: keeps the same window as the sliding predictor, then re-factorises from scratch.
// Dynamic Eigen storage (a fixed 200x200 trips Eigen's stack limit); sizes do not change
// between iterations, so it is allocated once.
struct NaiveAxis {
  Eigen::MatrixXd k;
  Eigen::LLT<Eigen::MatrixXd> llt;
  Eigen::VectorXd y, alpha, k_star, dk_star, v;
};

double naive_kernel(const QuasiPeriodicHyperparameters& h, double tau) {
  const double s = std::sin(M_PI * tau / h.period_s);
  return h.signal_variance *
         std::exp(-tau * tau / (2 * h.length_scale_s * h.length_scale_s) -
                  2 * s * s / (h.periodic_length_scale * h.periodic_length_scale));
}

void naive_cycle(const SlidingWindowGp& window, const QuasiPeriodicHyperparameters& h,
                 double t_first, NaiveAxis& a, AxisPrediction& out) {
  const int n = window.size();
  a.k.resize(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j <= i; ++j)
      a.k(i, j) = a.k(j, i) = naive_kernel(h, window.time_s(i) - window.time_s(j));
  for (int i = 0; i < n; ++i) a.k(i, i) += window.noise_variance(i);
  a.llt.compute(a.k);
  a.y.resize(n);
  for (int i = 0; i < n; ++i) a.y(i) = window.value(i) - window.window_mean();
  a.alpha = a.llt.solve(a.y);
  a.k_star.resize(n);
  a.dk_star.resize(n);
  for (int p = 0; p < kHorizonPoints; ++p) {
    const double t = t_first + p * kSamplePeriod_s;
    for (int i = 0; i < n; ++i) {
      const double tau = t - window.time_s(i);
      const double kv = naive_kernel(h, tau);
      a.k_star(i) = kv;
      a.dk_star(i) =
          kv * (-tau / (h.length_scale_s * h.length_scale_s) -
                2 * M_PI / (h.period_s * h.periodic_length_scale * h.periodic_length_scale) *
                    std::sin(2 * M_PI * tau / h.period_s));
    }
    out.mean(p) = window.window_mean() + a.k_star.dot(a.alpha);
    out.mean_rate(p) = a.dk_star.dot(a.alpha);
    if (p == 0 || p == kHorizonPoints - 1) {
      a.v = a.llt.matrixL().solve(a.k_star);
      out.latent_variance(p) = h.signal_variance - a.v.squaredNorm();
    }
  }
}

void BM_GpCycleNaiveRefactorisation(benchmark::State& state) {
  static MotionPredictor predictor;
  static NaiveAxis axes[kGpOutputs];
  static AxisPrediction out;
  const MotionPredictorConfig config = bench_config();
  predictor.configure(config);
  long k = 0;
  for (; k < 600; ++k)
    predictor.add_coordinates(k * kTrackerPeriod_s, sample_at(k * kTrackerPeriod_s));
  for (auto _ : state) {
    const double t = k * kTrackerPeriod_s;
    state.PauseTiming();  // only the window bookkeeping; its factor is not used below
    predictor.add_coordinates(t, sample_at(t));
    state.ResumeTiming();
    for (int a = 0; a < kGpOutputs; ++a)
      naive_cycle(predictor.axis(a), config.axes[static_cast<std::size_t>(a)], t + 0.015, axes[a],
                  out);
    benchmark::DoNotOptimize(out.mean(kHorizonPoints - 1));
    ++k;
  }
}
BENCHMARK(BM_GpCycleNaiveRefactorisation)->Unit(benchmark::kMicrosecond);

// Records each benchmark's real and CPU time (the median with --benchmark_repetitions) so the
// ratio can be printed after the run. CPU time is the figure to quote on a shared machine: other
// processes stretch the wall clock of both sides differently.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      const bool single = r.run_type == Run::RT_Iteration && r.repetitions <= 1;
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (single || median) {
        times_[r.run_name.function_name] = r.GetAdjustedRealTime();
        cpu_times_[r.run_name.function_name] = r.GetAdjustedCPUTime();
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> times_, cpu_times_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const auto sliding = reporter.times_.find("BM_GpCycleSliding");
  const auto naive = reporter.times_.find("BM_GpCycleNaiveRefactorisation");
  if (sliding != reporter.times_.end() && naive != reporter.times_.end()) {
    const double sliding_cpu = reporter.cpu_times_["BM_GpCycleSliding"];
    const double naive_cpu = reporter.cpu_times_["BM_GpCycleNaiveRefactorisation"];
    std::printf(
        "GP cycle, 6 axes, n_D = %d, 31 points: sliding %.1f us, naive refactorisation %.1f us, "
        "ratio %.1fx "
        "(CPU time: %.1f vs %.1f us, ratio %.1fx)\n",
        kGpWindow, sliding->second, naive->second, naive->second / sliding->second, sliding_cpu,
        naive_cpu, naive_cpu / sliding_cpu);
  }
  std::printf(
      "RAM: MotionPredictor (six GPs) %zu bytes (%.1f KiB), of which packed factors %zu bytes\n",
      sizeof(MotionPredictor), sizeof(MotionPredictor) / 1024.0,
      kGpOutputs * sizeof(SlidingCholesky));
  benchmark::Shutdown();
  return 0;
}
