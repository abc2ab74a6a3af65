#include "hal/robot/real_time.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstring>

namespace needle::hal {

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

PeriodicTimer::PeriodicTimer(double period_s)
    : period_ns_(static_cast<std::int64_t>(std::llround(period_s * 1e9))) {
  next_ns_ = monotonic_ns() + period_ns_;
}

double PeriodicTimer::wait() {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(next_ns_ / 1000000000LL);
  ts.tv_nsec = static_cast<long>(next_ns_ % 1000000000LL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  const double late_us = static_cast<double>(monotonic_ns() - next_ns_) * 1e-3;
  next_ns_ += period_ns_;
  return late_us;
}

std::string enter_real_time_scheduling(int priority, int cpu) {
  std::string warnings;
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (sched_setaffinity(0, sizeof(set), &set) != 0)
      warnings +=
          "CPU affinity " + std::to_string(cpu) + " not permitted (" + std::strerror(errno) + "). ";
  }
  sched_param sp{};
  sp.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
    warnings += std::string("SCHED_FIFO not permitted (") + std::strerror(errno) +
                "): running with normal priority. ";
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    warnings +=
        std::string("mlockall not permitted (") + std::strerror(errno) + "): pages may fault. ";
  return warnings;
}

}  // namespace needle::hal
