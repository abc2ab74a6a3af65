#!/usr/bin/env bash
# The controller's worst step() instruction count with the operator display on (and a
# client attached) must stay within 1 % of the count without it. Both runs under callgrind,
# one region per step(); threads counted separately (--separate-threads) so only the control
# thread's regions (thread 1) are compared: the display's own threads run beside it.
# usage: run_display_instructions.sh DRIVER DURATION_S GP_PARAMETER_FILE
set -euo pipefail
driver=$1 duration=$2 params=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

worst_of() {  # mode -> "regions worst mean" of the control thread
  local mode=$1
  valgrind --tool=callgrind --callgrind-out-file="$work/$mode.cg" --collect-atstart=yes --separate-threads=yes \
    --dump-instr=no --compress-strings=no --compress-pos=no "$driver" "$mode" "$duration" "$params" \
    > "$work/$mode.log" 2>&1 || { cat "$work/$mode.log"; echo "FAIL: driver ($mode) failed under callgrind"; exit 1; }
  shopt -s nullglob
  local parts=("$work/$mode.cg".*-01)
  ((${#parts[@]})) || { echo "FAIL: no regions of thread 1 ($mode)"; exit 1; }
  for f in "${parts[@]}"; do grep -E '^(summary|totals):' "$f" | head -1 | awk '{print $2}'; done |
    awk 'BEGIN{m=0;s=0;n=0} {n++; s+=$1; if ($1>m) m=$1} END{printf "%d %d %d\n", n, m, (n?s/n:0)}'
}

read -r n_off worst_off mean_off < <(worst_of off)
read -r n_on worst_on mean_on < <(worst_of on)
grep -h '^display ' "$work/on.log" || true
diff=$(awk -v a="$worst_on" -v b="$worst_off" 'BEGIN{printf "%.3f", 100*(a-b)/b}')
mean_diff=$(awk -v a="$mean_on" -v b="$mean_off" 'BEGIN{printf "%.3f", 100*(a-b)/b}')
printf 'display off: %d steps, worst %d, mean %d instructions\n' "$n_off" "$worst_off" "$mean_off"
printf 'display on : %d steps, worst %d, mean %d instructions\n' "$n_on" "$worst_on" "$mean_on"
printf 'difference : worst %s %%, mean %s %% (limit 1 %%)\n' "$diff" "$mean_diff"
awk -v d="$diff" 'BEGIN{exit !(d < 1.0 && d > -1.0)}' || { echo "FAIL: worst step differs by $diff %"; exit 1; }
