#pragma once
// The real-time loop's clock and pacing on Linux: CLOCK_MONOTONIC, wake-ups at absolute times
// (clock_nanosleep TIMER_ABSTIME, so lateness never accumulates), SCHED_FIFO, mlockall and CPU
// affinity where permitted.
#include <cstdint>
#include <string>

#include "firmware/control/controller_io.hpp"

namespace needle::hal {

std::int64_t monotonic_ns();

class MonotonicClock final : public control::StageClock {
 public:
  std::int64_t now_ns() override { return monotonic_ns(); }
};

// Periodic wake-ups at absolute times; the first deadline is one period after construction.
class PeriodicTimer {
 public:
  explicit PeriodicTimer(double period_s);
  // Sleeps until the next deadline; returns the lateness of the wake-up [us].
  double wait();
  // True when the next deadline has already passed (this cycle overran).
  bool overrun() const { return monotonic_ns() > next_ns_; }

 private:
  std::int64_t period_ns_;
  std::int64_t next_ns_;
};

// SCHED_FIFO at `priority`, mlockall, and (cpu >= 0) pinning to that CPU, each where permitted;
// returns the warnings (empty when everything worked). Never fails: the loop runs either way.
std::string enter_real_time_scheduling(int priority = 80, int cpu = -1);

}  // namespace needle::hal
