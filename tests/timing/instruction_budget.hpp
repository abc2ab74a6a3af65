#pragma once
// Marks the measured region of a timing-budget driver for callgrind. Outside valgrind these
// are no-ops (a few instructions), so the same binary also runs natively.
//
// Usage in a driver:   for (...) { needle::timing::begin_region(); step();
// needle::timing::end_region(); } run_callgrind_budget.sh then reports the worst and mean region
// cost in instructions.
#include <valgrind/callgrind.h>

namespace needle::timing {

// Zeroes the counters: the next end_region() measures from here.
inline void begin_region() { CALLGRIND_ZERO_STATS; }

// Dumps the counters of the region since begin_region() as one profile part.
inline void end_region() { CALLGRIND_DUMP_STATS_AT("region"); }

}  // namespace needle::timing
