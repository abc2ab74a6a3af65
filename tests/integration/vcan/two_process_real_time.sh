#!/usr/bin/env bash
# needle_controller against lbr_sim in real time on vcan0 (run inside with_vcan0.sh), the short
# insertion; then the same in lockstep; compare_runs.py x2: the real-time tip figures within twice
# the lockstep ones (wall-clock lateness and deadline misses reported, not gated).
# usage: two_process_real_time.sh BIN_DIR OUT_DIR GP_FILE
set -euo pipefail
bin=$1 out=$2 gp=$3
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
rm -rf "$out"; mkdir -p "$out"
bash "$here/short_path.sh" "$bin/codegen/path/plan_path" "$out"
for clock in realtime lockstep; do
  NEEDLE_DURATION_S=16 bash "$root/sim_host/runner/two_process_run.sh" "$bin" "$out/$clock" "$out/path.json" "$gp" "$clock"
  "$bin/sim_host/runner/score_run" --controller-log "$out/$clock/controller" --sim-log "$out/$clock/sim" \
    --path "$out/path.json" --out "$out/$clock/scored"
done
py=/usr/bin/python3; [[ -x $py ]] || py=python3
"$py" "$here/compare_runs.py" "$out/realtime/scored" "$out/lockstep/scored" x2
