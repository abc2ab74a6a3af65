#!/usr/bin/env bash
# The simulator's real-time clock is right: the in-process runner in real time (clock_nanosleep
# at Ts, the simulator's nodes on the wall clock) reaches tip figures within 2 x of the same run in
# lockstep (compare_runs.py x2; lateness and deadline misses reported, not gated). Before the
# plant kept its own time, real time covered ~0.15 s of plant time per 1.5 s and the tip strayed
# by up to 34 mm. usage: real_time_vs_lockstep.sh BIN_DIR GP_FILE OUT_DIR
set -euo pipefail
bin=$1 gp=$2 out=$3
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$out"; mkdir -p "$out"
bash "$here/vcan/short_path.sh" "$bin/codegen/path/plan_path" "$out"
run=("$bin/sim_host/runner/needle_insertion" --bus inproc --intervention "$out/intervention.json" --insertion-speed 0.02
     --gp-params "$gp" --duration-s 16 --no-baseline --no-plots --quiet)
"${run[@]}" --out "$out/realtime"
"${run[@]}" --lockstep --out "$out/lockstep"
py=/usr/bin/python3; [[ -x $py ]] || py=python3
"$py" "$here/vcan/compare_runs.py" "$out/realtime" "$out/lockstep" x2
