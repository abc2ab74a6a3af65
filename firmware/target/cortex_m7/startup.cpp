// Minimal Cortex-M7 start-up: vector table, .data/.bss initialisation, FPU enable,
// static constructors, then image_main(). No C library start-up code, so nothing pulls in malloc.
// The stack is painted before the run and its high-water mark reported after it: an image that
// used more than 3/4 of its stack fails (mps2_an500.ld sizes it).
#include <cstdint>

#include "firmware/target/cortex_m7/semihosting.hpp"

extern "C" {
extern std::uint32_t __data_start, __data_end, __data_load, __bss_start, __bss_end, __stack_bottom,
    __stack_top;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int image_main();
void reset_handler();
void fault_handler();
}

namespace {
using Handler = void (*)();

constexpr std::uint32_t kStackPaint = 0x5AC4E5A5u;

// Fills the stack from its bottom to just below the running frame with kStackPaint.
__attribute__((noinline)) void paint_stack() {
  std::uint32_t* sp = nullptr;
  __asm volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* word = &__stack_bottom; word < sp - 64; ++word) *word = kStackPaint;
}

// Bytes of stack ever used: from the top down to the lowest word that lost its paint.
std::uint32_t stack_used_bytes() {
  const std::uint32_t* word = &__stack_bottom;
  while (word < &__stack_top && *word == kStackPaint) ++word;
  return static_cast<std::uint32_t>(&__stack_top - word) * 4u;
}

// Prints "stack used <n> of <size> bytes"; false above 3/4 of the stack.
bool stack_within_margin() {
  const std::uint32_t size = static_cast<std::uint32_t>(&__stack_top - &__stack_bottom) * 4u;
  const std::uint32_t used = stack_used_bytes();
  needle::semihosting::write("stack used ");
  needle::semihosting::write_number(used);
  needle::semihosting::write(" of ");
  needle::semihosting::write_number(size);
  needle::semihosting::write(" bytes\n");
  if (used <= size / 4u * 3u) return true;
  needle::semihosting::write("FAIL stack: more than 3/4 used\n");
  return false;
}
}  // namespace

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
  paint_stack();
  for (Handler* ctor = __init_array_start; ctor < __init_array_end; ++ctor) (*ctor)();

  const int rc = image_main();
  const bool stack_ok = stack_within_margin();
  needle::semihosting::exit(rc == 0 && stack_ok);
}
