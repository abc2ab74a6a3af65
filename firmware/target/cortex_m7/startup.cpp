// Minimal Cortex-M7 start-up: vector table, .data/.bss initialisation, FPU enable,
// static constructors, then image_main(). No C library start-up code, so nothing pulls in malloc.
#include <cstdint>

#include "firmware/target/cortex_m7/semihosting.hpp"

extern "C" {
extern std::uint32_t __data_start, __data_end, __data_load, __bss_start, __bss_end, __stack_top;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int image_main();
void reset_handler();
void fault_handler();
}

namespace {
using Handler = void (*)();
}

// Initial stack pointer, reset, NMI, HardFault, MemManage, BusFault, UsageFault.
extern "C" __attribute__((section(".vectors"), used)) const Handler vector_table[] = {
    reinterpret_cast<Handler>(&__stack_top),
    reset_handler,
    fault_handler,
    fault_handler,
    fault_handler,
    fault_handler,
    fault_handler,
};

extern "C" void fault_handler() {
  needle::semihosting::write("cortex-m7: fault\n");
  needle::semihosting::exit(false);
}

extern "C" void reset_handler() {
  // Enable CP10/CP11 (the FPU) before any floating-point instruction runs.
  volatile std::uint32_t* const cpacr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  *cpacr = *cpacr | (0xFu << 20);
  __asm volatile("dsb\n isb" ::: "memory");

  const std::uint32_t* src = &__data_load;
  for (std::uint32_t* dst = &__data_start; dst < &__data_end;) *dst++ = *src++;
  for (std::uint32_t* dst = &__bss_start; dst < &__bss_end;) *dst++ = 0u;
  for (Handler* ctor = __init_array_start; ctor < __init_array_end; ++ctor) (*ctor)();

  const int rc = image_main();
  needle::semihosting::exit(rc == 0);
}
