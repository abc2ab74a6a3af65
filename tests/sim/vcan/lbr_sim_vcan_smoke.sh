#!/usr/bin/env bash
# lbr_sim_vcan_smoke.sh LBR_SIM VCAN_CAPTURE: lbr_sim on a real vcan0 (run through with_vcan0.sh),
# lockstep. can-utils play the master: canplayer sends NMT start + 200 SYNCs (5 ms apart, from a
# generated candump-format file: one process, as UML is slow to fork) while vcan_capture
# (tests/hal/vcan/vcan_capture.cpp) records the bus losslessly, or fails saying what it dropped.
# Checks: lbr_sim counted 200 SYNCs and ~60 tracker samples (1 s at 60 Hz, 3 % dropouts), its
# own candump-format log (bus.log) holds the frames candump saw, and canplayer replays that log
# onto vcan0 frame for frame, in order, and the simulator waited for a master that started after
# its idle timeout.
set -u
sim=$1
capture=$2
out=$(mktemp -d /dev/shm/lbr_sim_vcan.XXXXXX 2>/dev/null || mktemp -d)
fail() { echo "lbr_sim_vcan_smoke: $*" >&2; exit 1; }
source "$(dirname "$0")/../../../sim_host/runner/wait_for_sim.sh"

# start_capture LOG: vcan_capture creates LOG once its socket is bound.
start_capture() {
  "$capture" vcan0 "$1" 2> "$1.report" &
  dump=$!
  for _ in $(seq 1 200); do [[ -e $1 ]] && return 0; sleep 0.05; done
  fail "vcan_capture did not start: $(cat "$1.report")"
}
stop_capture() {  # stop_capture LOG: every frame read, none dropped
  kill -INT "$dump"
  wait "$dump" || fail "the capture of $1 is not lossless: $(cat "$1.report")"
}

start_capture "$out/candump.log"
timeout 120 "$sim" --bus vcan0 --clock lockstep --log-dir "$out" --idle-exit-s 2 > "$out/sim.out" 2> "$out/sim.err" &
simpid=$!
# The master starts more than --idle-exit-s after the simulator is up: the simulator must wait
# for its first frame (--first-frame-wait-s), as for a controller slow to start on a loaded host.
wait_for_sim "$out/sim.err" "$simpid" || fail "lbr_sim did not start"
sleep 3
{
  echo "(0000000000.000000) vcan0 000#0100"  # NMT start, all nodes
  for i in $(seq 1 200); do
    printf '(%010d.%06d) vcan0 080#%02X\n' $(( i * 5000 / 1000000 )) $(( i * 5000 % 1000000 )) $(( (i - 1) % 240 + 1 ))
  done
} > "$out/master.log"
timeout 60 canplayer -I "$out/master.log" || fail "canplayer could not send the master's frames"
wait "$simpid" || fail "lbr_sim failed: $(cat "$out/sim.err")"
stop_capture "$out/candump.log"
cat "$out/sim.out"

grep -q "syncs=200 " "$out/sim.out" || fail "lbr_sim did not see 200 SYNCs"
samples=$(sed -n 's/.*tracker_samples=\([0-9]*\).*/\1/p' "$out/sim.out")
[[ -n "$samples" && "$samples" -ge 50 && "$samples" -le 61 ]] || fail "tracker samples: '$samples'"
headers=$(grep -c " 190#" "$out/candump.log")
[[ "$headers" -eq "$samples" ]] || fail "candump saw $headers tracker headers, lbr_sim sent $samples"

# The simulator's log = the bus as candump saw it (the same frames; the order may differ where
# canplayer's next SYNC overtook the simulator's answers, as this master does not wait).
cut -d' ' -f3 "$out/candump.log" | sort > "$out/seen.txt"
cut -d' ' -f3 "$out/bus.log" | sort > "$out/logged_sorted.txt"
cut -d' ' -f3 "$out/bus.log" > "$out/logged.txt"
cmp -s "$out/seen.txt" "$out/logged_sorted.txt" || fail "bus.log differs from candump ($(wc -l < "$out/logged.txt") vs $(wc -l < "$out/seen.txt") lines)"

# canplayer replays the log.
start_capture "$out/replay.log"
timeout 60 canplayer -I "$out/bus.log" || fail "canplayer refused bus.log"
stop_capture "$out/replay.log"
cut -d' ' -f3 "$out/replay.log" > "$out/replayed.txt"
cmp -s "$out/replayed.txt" "$out/logged.txt" || fail "replay differs ($(wc -l < "$out/replayed.txt") vs $(wc -l < "$out/logged.txt") frames)"
echo "lbr_sim_vcan_smoke: ok ($(wc -l < "$out/logged.txt") frames, $samples tracker samples)"
rm -rf "$out"
