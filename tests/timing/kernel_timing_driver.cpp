// Timing-budget driver: the kernels' fixed workload (firmware/target/timing/kernel_timing.hpp)
// on the host under callgrind, one region per MPC step or GP cycle. The Cortex-M7 image runs the
// same workload under QEMU's instruction counter (firmware/target/cortex_m7/timing_main.cpp), so
// the two counts compare the same work on x86-64 and Thumb-2.
// Usage: kernel_timing_driver mpc|gp|controller|controller-limits
#include <cstdio>
#include <cstring>

#include "firmware/target/timing/kernel_timing.hpp"
#include "tests/timing/instruction_budget.hpp"

namespace {
class CallgrindMeter final : public needle::timing::RegionMeter {
 public:
  void begin() override { needle::timing::begin_region(); }
  void end() override { needle::timing::end_region(); }
};
}  // namespace

int main(int argc, char** argv) {
  const bool mpc = argc > 1 && std::strcmp(argv[1], "mpc") == 0;
  const bool gp = argc > 1 && std::strcmp(argv[1], "gp") == 0;
  const bool controller = argc > 1 && std::strcmp(argv[1], "controller") == 0;
  const bool limits = argc > 1 && std::strcmp(argv[1], "controller-limits") == 0;
  if (!mpc && !gp && !controller && !limits) {
    std::fprintf(stderr, "usage: kernel_timing_driver mpc|gp|controller|controller-limits\n");
    return 2;
  }
  CallgrindMeter meter;
  namespace timing = needle::timing;
  const timing::KernelTimingResult r = mpc          ? timing::run_mpc_timing(meter)
                                       : gp         ? timing::run_gp_timing(meter)
                                       : controller ? timing::run_controller_timing(meter)
                                                    : timing::run_controller_limits_timing(meter);
  std::printf("kernel_timing_driver %s: %d regions, %d failures, %d constrained, %d locked\n",
              argv[1], r.regions, r.failures, r.constrained, r.locked);
  return r.failures == 0 ? 0 : 1;
}
