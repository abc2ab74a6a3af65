#!/usr/bin/env bash
# Runs every test of the project on a fresh Debian bookworm machine (as root):
# installs dependencies, then for each preset configures, builds and runs its tests.
#   host-release : the whole host suite: unit, oracle, alloc (counting new/malloc around the hot
#                  loops), vcan (User-Mode Linux where the kernel has no CAN), fault, timing
#                  (callgrind instruction budgets), browser (operator display in headless Chromium)
#   host-asan    : the suite under AddressSanitizer + UndefinedBehaviorSanitizer (no vcan, no budgets)
#   host-fuzz    : clang + libFuzzer: every outside-data reader fuzzed for 15 s, regressions replayed
#   aarch64      : the suite cross-built, run under qemu-aarch64
#   cortex-m7    : bare-metal image: no heap/exception symbols, self-test under qemu-system-arm
# host-debug (same suite at -O0 with Eigen's runtime malloc assertions live) is a developer
# preset: `tests/run_all.sh host-debug`; CI leaves it out to stay well inside its time limit.
# usage: tests/run_all.sh [preset ...]     (default: all of the above)
set -euo pipefail
cd "$(dirname "$0")/.."

bash toolchains/install-deps.sh

presets=("$@")
if ((${#presets[@]} == 0)); then
  presets=(host-release host-asan host-fuzz aarch64 cortex-m7)
fi

jobs=$(nproc)
summary=()
for preset in "${presets[@]}"; do
  start=$(date +%s)
  echo "=== $preset: configure and build"
  cmake --preset "$preset" > /dev/null
  cmake --build --preset "$preset" -j "$jobs"
  echo "=== $preset: test"
  ctest --preset "$preset"
  summary+=("$preset: passed in $(( $(date +%s) - start )) s")
done

echo "=== all tests passed"
printf '  %s\n' "${summary[@]}"
