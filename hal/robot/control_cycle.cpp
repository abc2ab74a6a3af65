#include "hal/robot/control_cycle.hpp"

#include "hal/robot/real_time.hpp"

namespace needle::hal {

CycleResult run_control_cycle(CycleIo& io, control::Controller& controller, double now_s,
                              control::StageClock* clock, const CycleHooks& hooks) {
  CycleResult result;
  result.fresh = io.begin_cycle(now_s);
  if (hooks.before_step) hooks.before_step();
  const std::int64_t t0 = monotonic_ns();
  controller.step(now_s, io, clock);
  result.compute_us = static_cast<double>(monotonic_ns() - t0) * 1e-3;
  if (hooks.after_step) hooks.after_step();
  io.end_cycle();
  return result;
}

}  // namespace needle::hal
