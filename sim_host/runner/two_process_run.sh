#!/usr/bin/env bash
# One two-process run on a SocketCAN interface (vcan0: run inside hal/socketcan/with_vcan0.sh):
# lbr_sim (drives, tracker, plant truth) and needle_controller as separate processes.
#   two_process_run.sh BIN_DIR RUN_DIR PATH_FILE GP_FILE CLOCK [needle_controller options...]
# BIN_DIR: the build folder; RUN_DIR gets sim/ (lbr_sim logs) and controller/ (needle_controller
# logs); CLOCK: lockstep | realtime. Environment: NEEDLE_INTERFACE (vcan0), NEEDLE_SCENARIO,
# NEEDLE_SEED, NEEDLE_DURATION_S (40), NEEDLE_TARGET_ABC ("0 8 180": the default scenario's target),
# NEEDLE_SIM_PRIORITY (80: lbr_sim's SCHED_FIFO priority in real time, that of needle_controller, so
# on one CPU (User-Mode Linux) neither preempts the other on every frame: each reads the other's
# burst at once; 0: normal scheduling).
# Exit code: needle_controller's (lbr_sim's if it failed and the controller did not).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/wait_for_sim.sh"
bin=$1 run=$2 path=$3 gp=$4 clock=$5
shift 5
iface=${NEEDLE_INTERFACE:-vcan0}
duration=${NEEDLE_DURATION_S:-40}
read -r -a abc <<< "${NEEDLE_TARGET_ABC:-0 8 180}"
mkdir -p "$run/sim" "$run/controller"
sim_args=(--interface "$iface" --clock "$clock" --log-dir "$run/sim" --idle-exit-s 3)
[[ -n ${NEEDLE_SCENARIO:-} ]] && sim_args+=(--scenario "$NEEDLE_SCENARIO")
[[ -n ${NEEDLE_SEED:-} ]] && sim_args+=(--seed "$NEEDLE_SEED")
[[ $clock == realtime ]] && sim_args+=(--priority "${NEEDLE_SIM_PRIORITY:-80}")
"$bin/sim_host/sim/lbr_sim" "${sim_args[@]}" > "$run/sim/lbr_sim.out" 2> "$run/sim/lbr_sim.err" &
sim_pid=$!
wait_for_sim "$run/sim/lbr_sim.err" "$sim_pid"
ctl_args=(--interface "$iface" --gp-params "$gp" --path "$path" --target-abc-deg "${abc[@]}"
          --duration-s "$duration" --log-dir "$run/controller" --quiet)
[[ $clock == lockstep ]] && ctl_args+=(--lockstep)
set +e
"$bin/hal/app/needle_controller" "${ctl_args[@]}" "$@"
ctl_rc=$?
wait "$sim_pid"
sim_rc=$?
set -e
[[ $ctl_rc -ne 0 ]] && { echo "two_process_run: needle_controller exited $ctl_rc" >&2; exit "$ctl_rc"; }
[[ $sim_rc -ne 0 ]] && { echo "two_process_run: lbr_sim exited $sim_rc" >&2; cat "$run/sim/lbr_sim.err" >&2; exit "$sim_rc"; }
exit 0
