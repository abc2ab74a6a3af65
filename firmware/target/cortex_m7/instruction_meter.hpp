#pragma once
// SysTick as an instruction counter for the timing image. Under QEMU with `-icount shift=0`
// virtual time advances 1 ns per guest instruction and SysTick (processor clock, 25 MHz on the
// MPS2 board) counts that time, so ticks are instructions / 40. The ratio is not assumed: it is
// calibrated on a loop of known length (calibrate()). On real hardware the same code counts
// core clock cycles instead (SysTick on the processor clock), at one tick per cycle.
#include <cstdint>

#include "firmware/target/timing/kernel_timing.hpp"

namespace needle::m7 {

class InstructionMeter final : public timing::RegionMeter {
 public:
  static void start_systick() {
    *reg(kReload) = 0x00FFFFFFu;
    *reg(kCurrent) = 0u;
    *reg(kControl) = 0x5u;  // ENABLE | CLKSOURCE = processor clock, no interrupt
  }
  // Instructions per SysTick tick, from 2 x 2^20 loop instructions (subs + bne per turn).
  static double calibrate() {
    constexpr std::uint32_t kTurns = 1u << 20;
    const std::uint32_t t0 = now();
    std::uint32_t n = kTurns;
    __asm volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n) : : "cc");
    const std::uint32_t ticks = elapsed(t0, now());
    return ticks == 0u ? 0.0 : 2.0 * kTurns / ticks;
  }

  void begin() override { t0_ = now(); }
  void end() override {
    const std::uint32_t ticks = elapsed(t0_, now());
    worst_ticks_ = ticks > worst_ticks_ ? ticks : worst_ticks_;
    sum_ticks_ += ticks;
    ++regions_;
  }
  std::uint32_t worst_ticks() const { return worst_ticks_; }
  double mean_ticks() const {
    return regions_ == 0u ? 0.0 : static_cast<double>(sum_ticks_) / regions_;
  }

 private:
  static constexpr std::uint32_t kControl = 0xE000E010u, kReload = 0xE000E014u,
                                 kCurrent = 0xE000E018u;
  static volatile std::uint32_t* reg(std::uint32_t address) {
    return reinterpret_cast<volatile std::uint32_t*>(address);
  }
  static std::uint32_t now() { return *reg(kCurrent); }
  // The 24-bit counter runs down; one region must stay below 2^24 ticks (~670 M instructions).
  static std::uint32_t elapsed(std::uint32_t from, std::uint32_t to) {
    return (from - to) & 0x00FFFFFFu;
  }

  std::uint32_t t0_ = 0u, worst_ticks_ = 0u, regions_ = 0u;
  std::uint64_t sum_ticks_ = 0u;
};

}  // namespace needle::m7
