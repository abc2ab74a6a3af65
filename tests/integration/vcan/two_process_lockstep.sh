#!/usr/bin/env bash
# The product against the simulator as two processes on vcan0 (run inside with_vcan0.sh),
# lockstep, the short insertion of test_closed_loop_short; then the in-process runner on the same
# files; compare_runs.py: the same figures within 1e-6 (relative) + the acceptance limits.
# usage: two_process_lockstep.sh BIN_DIR OUT_DIR GP_FILE
set -euo pipefail
bin=$1 out=$2 gp=$3
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
rm -rf "$out"; mkdir -p "$out"
bash "$here/short_path.sh" "$bin/codegen/path/plan_path" "$out"
NEEDLE_DURATION_S=16 bash "$root/sim_host/runner/two_process_run.sh" "$bin" "$out/run" "$out/path.json" "$gp" lockstep
"$bin/sim_host/runner/score_run" --controller-log "$out/run/controller" --sim-log "$out/run/sim" --path "$out/path.json" \
  --out "$out/scored"
"$bin/sim_host/runner/needle_insertion" --bus inproc --lockstep --intervention "$out/intervention.json" \
  --insertion-speed 0.02 --gp-params "$gp" --duration-s 16 --no-baseline --no-plots --quiet --out "$out/inproc"
py=/usr/bin/python3; [[ -x $py ]] || py=python3
"$py" "$here/compare_runs.py" "$out/scored" "$out/inproc" 1e-6
