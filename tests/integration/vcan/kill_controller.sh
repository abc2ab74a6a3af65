#!/usr/bin/env bash
# kill -9 of needle_controller mid-insertion against lbr_sim in real time on vcan0 (run inside
# with_vcan0.sh), then a restarted controller, stopped by SIGTERM: check_kill.py reads the
# simulator's logs and the controller's summary.
# usage: kill_controller.sh BIN_DIR OUT_DIR GP_FILE
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/../../../sim_host/runner/wait_for_sim.sh"
bin=$1 out=$2 gp=$3
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$out"; mkdir -p "$out/sim" "$out/controller" "$out/restart"
bash "$here/short_path.sh" "$bin/codegen/path/plan_path" "$out"
# SCHED_FIFO 80, that of needle_controller (sim_host/runner/two_process_run.sh says why).
"$bin/sim_host/sim/lbr_sim" --interface vcan0 --clock realtime --priority 80 --log-dir "$out/sim" --idle-exit-s 60 \
  > "$out/sim/lbr_sim.out" 2> "$out/sim/lbr_sim.err" &
sim_pid=$!
trap 'kill $sim_pid 2>/dev/null || true' EXIT
wait_for_sim "$out/sim/lbr_sim.err" "$sim_pid"
py=/usr/bin/python3; [[ -x $py ]] || py=python3
# Waiting and clock reads without starting a process (no grep, sleep or date in the loop): under
# User-Mode Linux each fork and exec costs milliseconds of the one CPU the 5 ms loop runs on.
coproc NAP { read -r _; }  # a pipe nothing is written to: read -t on it is a sleep
nap() { read -r -t "$1" -u "${NAP[0]}" _ || true; }
says_insertion() { local lines=(); [[ -e $1 ]] && mapfile -t lines < "$1"; [[ "${lines[*]}" == *insertion* ]]; }
# A host too loaded to run the 5 ms loop in real time: skip (77) with the figures, not fail.
skip_if_overloaded() { if "$py" "$here/rt_overloaded.py" "$out/controller"; then echo "SKIP: $1"; exit 77; fi; }
ctl=("$bin/hal/app/needle_controller" --interface vcan0 --gp-params "$gp" --path "$out/path.json"
     --target-abc-deg 0 8 180 --feedback-timeout-us 4500)  # UML's bus round trip: p90 ~3.1 ms
"${ctl[@]}" --duration-s 60 --log-dir "$out/controller" 2> "$out/controller/stderr.log" &
ctl_pid=$!
# Mid-insertion: the progress line says "insertion" (every second of cycle time).
for ((i = 0; i < 300; ++i)); do
  says_insertion "$out/controller/stderr.log" && break
  if ! kill -0 $ctl_pid 2>/dev/null; then
    echo "needle_controller ended before the insertion"; cat "$out/controller/stderr.log"
    skip_if_overloaded "real time not achievable on this host now"; exit 1
  fi
  nap 0.2
done
if ! says_insertion "$out/controller/stderr.log"; then
  # Still running but never inserting: held or fault-stopped (deadline misses on a loaded host?).
  kill -TERM $ctl_pid 2>/dev/null || true
  wait $ctl_pid 2>/dev/null || true
  echo "no insertion within 60 s"; tail -c 300 "$out/controller/stderr.log"; echo
  skip_if_overloaded "real time not achievable on this host now"; exit 1
fi
nap 0.5
kill -9 $ctl_pid
wait $ctl_pid 2>/dev/null || true
echo "$EPOCHREALTIME" > "$out/killed_at_wall_s"
nap 1.0  # the drives' consumer time is 150 ms
# Restart: faults acknowledged by the operator; once running, SIGTERM: the controlled stop.
echo "$EPOCHREALTIME" > "$out/restart_at_wall_s"
"${ctl[@]}" --acknowledge-faults --duration-s 60 --quiet --log-dir "$out/restart" 2> "$out/restart/stderr.log" &
ctl_pid=$!
nap 4
echo "$EPOCHREALTIME" > "$out/sigterm_at_wall_s"
kill -TERM $ctl_pid
set +e
wait $ctl_pid
restart_rc=$?
echo "restart exit code $restart_rc" >> "$out/restart/stderr.log"
set -e
nap 0.5
kill -TERM $sim_pid; wait $sim_pid || true
trap - EXIT
# The restarted controller fault-stopped on deadline misses (a host too loaded for the 5 ms loop).
if [[ $restart_rc -ne 0 ]] && "$py" "$here/rt_overloaded.py" "$out/restart"; then
  "$py" "$here/check_kill.py" "$out" || true
  echo "SKIP: real time not achievable on this host now (restarted controller)"; exit 77
fi
"$py" "$here/check_kill.py" "$out"
