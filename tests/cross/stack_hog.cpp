// Negative control for the stack check of startup.cpp: an image that uses 80 KiB of its 96 KiB
// stack (more than the 3/4 allowed) must fail (cortex_m7_stack_check_detects_overuse).
#include <cstdint>

extern "C" int image_main() {
  volatile std::uint32_t big[80 * 1024 / 4];
  for (std::uint32_t i = 0; i < sizeof(big) / sizeof(big[0]); ++i) big[i] = i;
  return big[7] == 7u ? 0 : 1;
}
