// Negative control for the symbol check: an image that does use the heap and exceptions.
// cortex_m7_symbol_check_detects_heap expects check_image_symbols.sh to reject it.
#include <cstdlib>

void* volatile g_kept;  // stops the compiler from eliding the allocations

extern "C" int image_main() {
  g_kept = std::malloc(16);
  std::free(g_kept);
  g_kept = new int(3);
  delete static_cast<int*>(g_kept);
  return 0;
}
