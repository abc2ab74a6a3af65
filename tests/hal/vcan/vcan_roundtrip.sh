#!/usr/bin/env bash
# vcan_roundtrip.sh PATH: runs on vcan0 (inside with_vcan0.sh). Checks that the kernel is the one
# PATH names (native: not UML; uml: Debian's UML with its CAN modules; uml-built: CAN built in,
# no modules), then sends 500 frames with canplayer (one process: forks are slow in UML) while
# candump records; every frame must arrive, in order, and candump must report no drop.
set -u
path=$1
fail() { echo "vcan_roundtrip[$path]: $*" >&2; exit 1; }
out=$(mktemp -d /dev/shm/vcan_roundtrip.XXXXXX 2>/dev/null || mktemp -d)
trap 'rm -rf "$out"' EXIT

ip -details link show vcan0 | grep -qw vcan || fail "vcan0 is not a vcan device"
in_uml=0
grep -q "rootfstype=hostfs" /proc/cmdline && in_uml=1
case $path in
  native) ((in_uml == 0)) || fail "expected the host kernel, runs in UML" ;;
  uml) ((in_uml == 1)) && [[ -d /sys/module/vcan && -e /proc/modules ]] || fail "expected Debian's UML with vcan.ko" ;;
  uml-built) ((in_uml == 1)) && [[ ! -e /proc/modules ]] || fail "expected a UML with CAN built in (no modules)" ;;
esac

# -r: 16 MiB receive buffer (the default one overflowed in UML: 6 of a 500-frame burst dropped).
candump -L -d -r 16777216 vcan0 > "$out/seen.log" &
dump=$!
# candump is listening once it sees a frame of ours (id 7FF is not in the 500 below).
for _ in $(seq 1 100); do
  cansend vcan0 7FF#AA
  sleep 0.05
  grep -q " 7FF#AA" "$out/seen.log" && break
done
grep -q " 7FF#AA" "$out/seen.log" || fail "candump did not start"
for i in $(seq 0 499); do
  printf '(%010d.%06d) vcan0 %03X#%016X\n' 0 "$i" $((0x100 + i % 0x600)) $((i * 2654435761))
done > "$out/sent.log"
canplayer -I "$out/sent.log" || fail "canplayer failed"
sleep 0.3
kill -INT "$dump"; wait "$dump" 2>/dev/null
grep -v " 7FF#AA" "$out/seen.log" | cut -d' ' -f3 > "$out/seen.txt"
cut -d' ' -f3 "$out/sent.log" > "$out/sent.txt"
grep -q DROPCOUNT "$out/seen.log" && fail "candump dropped frames: $(grep DROPCOUNT "$out/seen.log")"
cmp -s "$out/sent.txt" "$out/seen.txt" || fail "received $(wc -l < "$out/seen.txt") of 500 frames, or out of order"
echo "vcan_roundtrip[$path]: 500 of 500 frames in order on vcan0 ($(uname -r))"
