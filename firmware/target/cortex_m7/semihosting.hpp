#pragma once
// Arm semihosting (SYS_WRITE0, SYS_EXIT) so the image can report to qemu-system-arm.
// Only used by the test image; a production image has no debugger attached.
#include <cstdint>

namespace needle::semihosting {

inline int call(int op, const void* arg) {
  register int r0 __asm("r0") = op;
  register const void* r1 __asm("r1") = arg;
  __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

inline void write(const char* text) { call(0x04, text); }

// Writes value in decimal.
inline void write_number(std::uint64_t value) {
  char text[24];
  int i = 23;
  text[i] = '\0';
  do {
    text[--i] = static_cast<char>('0' + value % 10u);
    value /= 10u;
  } while (value != 0u && i > 0);
  write(text + i);
}

[[noreturn]] inline void exit(bool success) {
  // ADP_Stopped_ApplicationExit makes QEMU exit with 0, RunTimeErrorUnknown with 1.
  const int reason = success ? 0x20026 : 0x20023;
  call(0x18, reinterpret_cast<const void*>(reason));
  for (;;) {
  }
}

}  // namespace needle::semihosting
