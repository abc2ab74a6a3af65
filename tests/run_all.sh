#!/usr/bin/env bash
# Runs every test of the project on a fresh Debian bookworm machine (as root):
# installs dependencies, then for each preset configures, builds and runs its tests.
#   host-debug   : unit, oracle, alloc (EIGEN_RUNTIME_NO_MALLOC + counting new/malloc), vcan, fault, fuzz
#   host-asan    : the same suite under AddressSanitizer + UndefinedBehaviorSanitizer
#   host-release : instruction-count budgets (callgrind)
#   aarch64      : the suite cross-built, run under qemu-aarch64
#   cortex-m7    : bare-metal image: no heap/exception symbols, self-test under qemu-system-arm
# usage: tests/run_all.sh [preset ...]     (default: all of the above)
set -euo pipefail
cd "$(dirname "$0")/.."

bash toolchains/install-deps.sh

presets=("$@")
if ((${#presets[@]} == 0)); then
  presets=(host-debug host-asan host-release aarch64 cortex-m7)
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
