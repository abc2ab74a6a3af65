// Timing-budget driver: the GP part of the control loop under callgrind. After the window is
// full, runs `cycles` 5 ms control cycles with tracker samples arriving at 60 Hz (jittered,
// with `samples_per_arrival` samples delivered together to model a late batch); each cycle
// (add the arrived samples: pop / append; trim one axis's oldest bin, a rank-1 drop, as the
// controller does; predict 31 points for six axes with the variance at the first and last
// point) is one measured region
// (tests/timing/instruction_budget.hpp), and run_callgrind_budget.sh gates the worst one.
// Usage: gp_cycle_driver [cycles = 120] [samples_per_arrival = 1]
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "firmware/gp/motion_predictor.hpp"
#include "tests/timing/instruction_budget.hpp"

namespace {
using namespace needle;
using namespace needle::gp;

MotionPredictor g_predictor;
HorizonPrediction g_horizon;

Coordinates sample_at(double t) {
  Coordinates c;
  const double b = -10.0 * std::pow(std::cos(M_PI * t / 4.1), 4);
  c << b, 0.5 * b, 0.2 * b, 0.1 * std::sin(t), 0.05 * b, -0.02 * b;
  return c + Coordinates::Constant(0.05 * std::sin(977.0 * t));
}

double tracker_time(long k) { return k / 60.0 + 0.001 * std::sin(1.7 * static_cast<double>(k)); }
}  // namespace

int main(int argc, char** argv) {
  const long cycles = argc > 1 ? std::atol(argv[1]) : 120;
  const int per_arrival = argc > 2 ? std::atoi(argv[2]) : 1;
  MotionPredictorConfig config;
  for (auto& h : config.axes) h = {30.0, 12.0, 1.3, 4.1, 0.02};
  config.deferred_work = true;
  config.autoregression.enabled = true;  // the product's predictor: GPs stacked with the ARs
  if (!g_predictor.configure(config).ok()) return 2;
  long next = 0;  // next tracker sample index
  while (!g_predictor.ready() || !(g_predictor.stack_weights()(0, 0) < 1.0)) {
    if (next > 60 * 120) return 3;  // two minutes without the stack in use
    g_predictor.add_coordinates(tracker_time(next), sample_at(tracker_time(next)));
    for (int step = 0; step < 3; ++step) g_predictor.deferred_step();  // 5 ms cycles at 60 Hz
    ++next;
  }
  const double t0 = tracker_time(next);
  // The controller predicts every cycle, so the horizon's knot rows are kept from the cycle
  // before (hermite_horizon.hpp); the first prediction after a reset computes them all.
  g_predictor.predict_horizon(t0 - kSamplePeriod_s + 0.015, g_horizon);
  for (long cycle = 0; cycle < cycles; ++cycle) {
    const double now = t0 + cycle * kSamplePeriod_s;
    needle::timing::begin_region();
    // Samples arrive in groups of per_arrival (a late packet carries several).
    bool inserted = false;
    while (tracker_time(next + per_arrival - 1) <= now) {
      for (int s = 0; s < per_arrival; ++s, ++next)
        g_predictor.add_coordinates(tracker_time(next), sample_at(tracker_time(next)));
      inserted = true;
    }
    g_predictor.deferred_step(inserted);  // as Controller::step() calls it
    g_predictor.predict_horizon(now + 0.015, g_horizon);
    needle::timing::end_region();
  }
  std::printf("window %d samples, %u accepted, horizon end %.6f mm\n", g_predictor.window_size(),
              g_predictor.counters().accepted, g_horizon.mean(0, kHorizonPoints - 1));
  // Every axis holds n_D bins, or n_D + 1 until its trim.
  for (int i = 0; i < kGpOutputs; ++i) {
    const int n = g_predictor.axis(i).size();
    if (n < config.window_samples || n > config.window_samples + 1) return 1;
  }
  return 0;
}
