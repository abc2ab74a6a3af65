#!/usr/bin/env bash
# Runs every test of the project on a fresh Debian bookworm machine (as root):
# installs dependencies, checks the style (tests/style/check_style.sh: clang-format, function
# length), then for each preset configures, builds and runs its tests.
#   host-release : the whole host suite: unit, oracle, alloc (counting new/malloc around the hot
#                  loops), vcan (User-Mode Linux where the kernel has no CAN), fault, timing
#                  (callgrind instruction budgets), browser (operator display in headless Chromium)
#   host-asan    : the suite under AddressSanitizer + UndefinedBehaviorSanitizer (no vcan, no budgets)
#   host-fuzz    : clang + libFuzzer: every outside-data reader fuzzed for 15 s, regressions replayed
#   aarch64      : the suite cross-built, run under qemu-aarch64
#   cortex-m7    : bare-metal image: no heap/exception symbols, self-test under qemu-system-arm
# host-debug (same suite at -O0 with Eigen's runtime malloc assertions live) is a developer
# preset: `tests/run_all.sh host-debug`; CI leaves it out to stay well inside its time limit.
# Every stage (dependencies, and configure / build / test of each preset) prints its wall time,
# and a table of them closes the run, so the slow stage of a CI run is visible in its log.
# usage: tests/run_all.sh [preset ...]     (default: all of the above)
set -euo pipefail
cd "$(dirname "$0")/.."

stage_times=()
# timed <label> <command...>: runs the command, records and prints its wall time.
timed() {
  local label=$1
  shift
  local start
  start=$(date +%s)
  "$@"
  local took=$(($(date +%s) - start))
  stage_times+=("$(printf '%-26s %5d s' "$label" "$took")")
  echo "=== $label: $took s"
}

run_start=$(date +%s)
timed "install-deps" bash toolchains/install-deps.sh
timed "style" bash tests/style/check_style.sh

presets=("$@")
if ((${#presets[@]} == 0)); then
  presets=(host-release host-asan host-fuzz aarch64 cortex-m7)
fi

jobs=$(nproc)
for preset in "${presets[@]}"; do
  echo "=== $preset: configure"
  timed "$preset configure" cmake --preset "$preset" > /dev/null
  echo "=== $preset: build"
  timed "$preset build" cmake --build --preset "$preset" -j "$jobs"
  echo "=== $preset: test"
  timed "$preset test" ctest --preset "$preset"
done

echo "=== all tests passed in $(($(date +%s) - run_start)) s"
printf '  %s\n' "${stage_times[@]}"
