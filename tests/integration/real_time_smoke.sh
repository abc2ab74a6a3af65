#!/usr/bin/env bash
# The runner's real-time mode (absolute-time clock_nanosleep at Ts, SCHED_FIFO + mlockall where
# permitted, else a warning): 3 s (start-up only) over the in-process bus must take about 3 s of wall clock and
# record per-cycle timing. Deadline misses and lateness are reported, not gated (a shared 2-core
# machine has no real-time guarantees).
# usage: real_time_smoke.sh NEEDLE_INSERTION GP_PARAMETER_FILE OUT_DIR
set -euo pipefail
runner=$1
gp=$2
out=$3
rm -rf "$out"
mkdir -p "$out"
start=$(date +%s.%N)
# 3 s is shorter than the GP window takes to fill (the insertion cannot start), so the runner
# ends with exit code 3, "never left start-up": expected here, anything else is a failure.
rc=0
"$runner" --bus inproc --duration-s 3 --no-baseline --no-plots --quiet --gp-params "$gp" --out "$out" 2> "$out/stderr.txt" || rc=$?
end=$(date +%s.%N)
cat "$out/stderr.txt"
if ((rc != 3)); then
  echo "expected exit code 3 (never left start-up) from a 3 s run, got $rc"
  exit 1
fi
py=/usr/bin/python3; [[ -x $py ]] || py=python3
"$py" - "$out/summary.json" "$start" "$end" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
wall = float(sys.argv[3]) - float(sys.argv[2])
ok = True
def check(name, cond, value):
    global ok
    ok &= cond
    print(f"{name:28s} {value!s:>14s}  {'ok' if cond else 'FAIL'}")
check("lockstep", s["lockstep"] is False, s["lockstep"])
check("cycles", s["cycles"] == 600, s["cycles"])
# GP fit skipped (--gp-params): start-up is path planning + bus bring-up, well under 3 s.
check("wall clock [s] in 2.9..8", 2.9 <= wall <= 8.0, f"{wall:.2f}")
check("compute p99 recorded [us]", s["cycle_compute_us"]["p99"] > 0, f'{s["cycle_compute_us"]["p99"]:.1f}')
check("lateness max recorded [us]", s["cycle_lateness_us_max"] > 0, f'{s["cycle_lateness_us_max"]:.1f}')
print(f'{"deadline misses (reported)":28s} {s["deadline_misses"]:>14d}')
sys.exit(0 if ok else 1)
PY
