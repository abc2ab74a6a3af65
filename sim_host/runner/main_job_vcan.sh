#!/usr/bin/env bash
# The main job's bus part, run inside hal/socketcan/with_vcan0.sh: the operator's workflow with
# the simulator standing in for the patient and the robot, every step its own process on vcan0.
#   STEP record: the tracker before the intervention (lbr_sim, another session's seed;
#                needle_controller record, drives braked)         -> OUT/preop/trace.csv
#   (between the two, outside User-Mode Linux: gp_fit -> OUT/gp_parameters.json)
#   STEP runs:   the insertion, predictive (lbr_sim + needle_controller) -> OUT/runs/predictive/,
#                then the reactive baseline                        -> OUT/runs/reactive/
#   STEP predictive | reactive: only that run (run_needle_insertion.sh runs the two at once,
#                each in its own with_vcan0.sh)
# usage: main_job_vcan.sh BIN_DIR OUT CLOCK STEP   (CLOCK: lockstep | realtime; path in OUT/path.json)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/wait_for_sim.sh"
bin=$1 out=$2 clock=$3 step=$4
here=$(cd "$(dirname "$0")" && pwd)
lock=(); [[ $clock == lockstep ]] && lock=(--lockstep)
read -r -a abc <<< "${NEEDLE_TARGET_ABC:-0 8 180}"
seed=${NEEDLE_SEED:-1}  # the default scenario's own seed is 1

if [[ $step == record ]]; then
echo "== record the tracker (${NEEDLE_RECORD_S:-70} s, drives braked)"
mkdir -p "$out/preop"
sim_rt=(); [[ $clock == realtime ]] && sim_rt=(--priority "${NEEDLE_SIM_PRIORITY:-80}")  # as two_process_run.sh
"$bin/sim_host/sim/lbr_sim" --interface vcan0 --clock "$clock" --seed $((seed + 1000)) --idle-exit-s 3 "${sim_rt[@]}" \
  > "$out/preop/lbr_sim.out" 2> "$out/preop/lbr_sim.err" &
sim_pid=$!
wait_for_sim "$out/preop/lbr_sim.err" "$sim_pid"
"$bin/hal/app/needle_controller" record --interface vcan0 "${lock[@]}" --duration-s "${NEEDLE_RECORD_S:-70}" \
  --path "$out/path.json" --target-abc-deg "${abc[@]}" --out "$out/preop/trace.csv" --log-dir "$out/preop/controller" --quiet
wait "$sim_pid"
exit 0
fi

variants=(predictive reactive)
[[ $step == runs ]] || variants=("$step")
for variant in "${variants[@]}"; do
  [[ $variant == predictive || $variant == reactive ]] || { echo "main_job_vcan.sh: unknown step $variant"; exit 2; }
  echo "== insertion, $variant ($clock)"
  extra=(); [[ $variant == reactive ]] && extra=(--reactive)
  bash "$here/two_process_run.sh" "$bin" "$out/runs/$variant" "$out/path.json" \
    "$out/gp_parameters.json" "$clock" "${extra[@]}"
done
