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
py=/usr/bin/python3; [[ -x $py ]] || py=python3
for clock in realtime lockstep; do
  extra=(); [[ $clock == realtime ]] && extra=(--feedback-timeout-us 4500)  # UML's bus round trip: p90 ~3.1 ms
  if ! NEEDLE_DURATION_S=16 bash "$root/sim_host/runner/two_process_run.sh" "$bin" "$out/$clock" "$out/path.json" "$gp" "$clock" "${extra[@]}"; then
    # A host too loaded to run the 5 ms loop in real time: skip (77) with the figures, not fail.
    [[ $clock == realtime ]] && "$py" "$here/rt_overloaded.py" "$out/$clock/controller" && { echo "SKIP: real time not achievable on this host now"; exit 77; }
    exit 1
  fi
  "$bin/sim_host/runner/score_run" --controller-log "$out/$clock/controller" --sim-log "$out/$clock/sim" \
    --path "$out/path.json" --out "$out/$clock/scored"
done
"$py" "$here/rt_overloaded.py" "$out/realtime/controller" && { echo "SKIP: real time not achievable on this host now"; exit 77; }
"$py" "$here/compare_runs.py" "$out/realtime/scored" "$out/lockstep/scored" x2
