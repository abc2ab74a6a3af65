#!/usr/bin/env bash
# Runs a timing-budget driver under callgrind and gates the worst measured region
# (begin_region()/end_region() in tests/timing/instruction_budget.hpp) on an instruction budget.
# Instruction counts are repeatable to the instruction on this machine; wall clock is not.
#
# usage: run_callgrind_budget.sh NAME BUDGET_INSTRUCTIONS DRIVER [ARGS...]
set -euo pipefail
name=$1 budget=$2; shift 2

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" --collect-atstart=yes \
  --dump-instr=no --compress-strings=no --compress-pos=no "$@" > "$work/driver.log" 2>&1 || {
  cat "$work/driver.log"; echo "FAIL: driver failed under callgrind"; exit 1; }

# Each end_region() writes one part file with a "summary: <Ir>" line.
shopt -s nullglob
parts=("$work"/cg.out.*)
if ((${#parts[@]} == 0)); then
  echo "FAIL: no measured regions (did the driver call end_region()?)"; exit 1
fi
read -r count worst mean < <(for f in "${parts[@]}"; do grep -E '^(summary|totals):' "$f" | head -1 | awk '{print $2}'; done |
  awk 'BEGIN{m=0;s=0;n=0} {n++; s+=$1; if ($1>m) m=$1} END{printf "%d %d %d\n", n, m, (n?s/n:0)}')

printf '%s: %d regions, worst %d instructions, mean %d, budget %d (%.1f %% used)\n' \
  "$name" "$count" "$worst" "$mean" "$budget" "$(awk -v w="$worst" -v b="$budget" 'BEGIN{print 100*w/b}')"
if ((worst > budget)); then
  echo "FAIL: $name worst region $worst exceeds budget $budget"; exit 1
fi
