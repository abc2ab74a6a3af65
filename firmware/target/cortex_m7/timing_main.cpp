// Timing image of the Cortex-M7: runs the kernels' fixed workload (firmware/target/timing/
// kernel_timing.hpp) and prints, per kernel, the worst and mean region in Thumb-2 instructions
// as QEMU counts them (run with -icount shift=0; tests/cross/run_timing_qemu.sh). The same
// workload is counted on the host by callgrind (tests/timing/kernel_timing_driver.cpp).
#include <cstdint>

#include "firmware/target/cortex_m7/instruction_meter.hpp"
#include "firmware/target/cortex_m7/semihosting.hpp"

namespace {

using needle::semihosting::write_number;

// "<name> regions <n> failures <f> worst <instructions> mean <instructions>"
void report(const char* name, const needle::timing::KernelTimingResult& r,
            const needle::m7::InstructionMeter& m, double instructions_per_tick) {
  needle::semihosting::write(name);
  needle::semihosting::write(" regions ");
  write_number(static_cast<std::uint64_t>(r.regions));
  needle::semihosting::write(" failures ");
  write_number(static_cast<std::uint64_t>(r.failures));
  needle::semihosting::write(" worst ");
  write_number(static_cast<std::uint64_t>(m.worst_ticks() * instructions_per_tick + 0.5));
  needle::semihosting::write(" mean ");
  write_number(static_cast<std::uint64_t>(m.mean_ticks() * instructions_per_tick + 0.5));
  needle::semihosting::write("\n");
}

}  // namespace

extern "C" int image_main() {
  needle::m7::InstructionMeter::start_systick();
  const double per_tick = needle::m7::InstructionMeter::calibrate();
  needle::semihosting::write("instructions per tick x1000 ");
  write_number(static_cast<std::uint64_t>(per_tick * 1000.0 + 0.5));
  needle::semihosting::write("\n");
  if (!(per_tick > 0.0)) return 1;

  needle::m7::InstructionMeter mpc_meter, gp_meter, controller_meter;
  const needle::timing::KernelTimingResult mpc = needle::timing::run_mpc_timing(mpc_meter);
  report("mpc_step", mpc, mpc_meter, per_tick);
  const needle::timing::KernelTimingResult gp = needle::timing::run_gp_timing(gp_meter);
  report("gp_cycle", gp, gp_meter, per_tick);
  const needle::timing::KernelTimingResult controller =
      needle::timing::run_controller_timing(controller_meter);
  report("controller_step", controller, controller_meter, per_tick);
  needle::m7::InstructionMeter limits_meter;
  const needle::timing::KernelTimingResult limits =
      needle::timing::run_controller_limits_timing(limits_meter);
  report("controller_limits_step", limits, limits_meter, per_tick);
  return mpc.failures == 0 && gp.failures == 0 && controller.failures == 0 && limits.failures == 0
             ? 0
             : 1;
}
