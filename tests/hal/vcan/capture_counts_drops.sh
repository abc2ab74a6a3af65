#!/usr/bin/env bash
# capture_counts_drops.sh VCAN_CAPTURE: runs on vcan0 (inside with_vcan0.sh). Shows that
# vcan_capture's "lossless" verdict can fail: with a tiny receive buffer and the capture stopped
# (SIGSTOP) while 500 frames pass, it must report drops and exit 3; with its default buffer and
# running, the same 500 frames must all be in its log and it must exit 0.
set -u
capture=$1
fail() { echo "capture_counts_drops: $*" >&2; exit 1; }
out=$(mktemp -d /dev/shm/capture_drops.XXXXXX 2>/dev/null || mktemp -d)
trap 'rm -rf "$out"' EXIT
for i in $(seq 0 499); do printf '(%010d.%06d) vcan0 123#%016X\n' 0 "$i" "$i"; done > "$out/sent.log"

start() {  # start LOG [RCVBUF]
  rm -f "$1"
  "$capture" vcan0 "$@" 2> "$1.report" &
  pid=$!
  for _ in $(seq 1 200); do [[ -e $1 ]] && return 0; sleep 0.05; done
  fail "vcan_capture did not start: $(cat "$1.report")"
}

# 1. Stopped, with the smallest buffer the kernel allows: frames must be dropped, and said so.
start "$out/small.log" 1
kill -STOP "$pid"
canplayer -I "$out/sent.log" || fail "canplayer failed"
kill -CONT "$pid"
sleep 0.2
kill -INT "$pid"; wait "$pid"; rc=$?
cat "$out/small.log.report"
((rc == 3)) || fail "a capture that lost frames exited $rc, not 3"
kept=$(wc -l < "$out/small.log")
dropped=$(sed -n 's/.* \([0-9]*\) dropped.*/\1/p' "$out/small.log.report")
((kept + dropped == 500)) || fail "kept $kept + dropped $dropped != 500 frames sent"

# 2. Running, default buffer: all 500, in order, exit 0.
start "$out/full.log"
canplayer -I "$out/sent.log" || fail "canplayer failed"
sleep 0.2
kill -INT "$pid"; wait "$pid"; rc=$?
cat "$out/full.log.report"
((rc == 0)) || fail "the lossless run exited $rc"
cut -d' ' -f3 "$out/sent.log" > "$out/sent.txt"
cut -d' ' -f3 "$out/full.log" > "$out/full.txt"
cmp -s "$out/sent.txt" "$out/full.txt" || fail "the capture's log differs from the frames sent"
echo "capture_counts_drops: ok (stopped: $kept kept + $dropped dropped; running: 500 of 500)"
