#pragma once
// Invariant checks of the fuzz targets. A violated invariant aborts: libFuzzer records the input
// as a crash, and the replay test (test_fuzz_regressions) dies on it, so both builds fail on it.
#include <cstdio>
#include <cstdlib>

#define NEEDLE_FUZZ_CHECK(condition)                                                   \
  do {                                                                                 \
    if (!(condition)) {                                                                \
      std::fprintf(stderr, "%s:%d: fuzz invariant violated: %s\n", __FILE__, __LINE__, \
                   #condition);                                                        \
      std::abort();                                                                    \
    }                                                                                  \
  } while (false)
