#!/usr/bin/env bash
# with_vcan0.sh CMD [ARGS...]
#
# Runs CMD with a real kernel vcan0 present and exits with CMD's exit code.
#   1. vcan0 already exists                      -> run CMD here.
#   2. the kernel can make one (modprobe vcan)    -> create vcan0, run CMD here.
#   3. otherwise (no CONFIG_CAN, e.g. this CI)    -> boot User-Mode Linux with the host
#      filesystem as its root, load the CAN modules, raise vcan0 and run CMD inside; CMD's
#      exit code travels out through a file, because UML's own exit code does not carry it.
# NEEDLE_VCAN_MODE=native|uml forces a path (native fails if the kernel cannot make vcan0).
# Environment and working directory are carried into UML.
set -euo pipefail

if (($# == 0)); then
  echo "usage: with_vcan0.sh CMD [ARGS...]" >&2
  exit 2
fi

mode=${NEEDLE_VCAN_MODE:-auto}

vcan0_is_up() { ip link show vcan0 2>/dev/null | grep -q "UP"; }

native_vcan0() {
  vcan0_is_up && return 0
  local sudo=""
  [[ $(id -u) -ne 0 ]] && sudo="sudo -n"
  $sudo modprobe vcan 2>/dev/null || true
  ip link show vcan0 >/dev/null 2>&1 || $sudo ip link add dev vcan0 type vcan 2>/dev/null || return 1
  $sudo ip link set dev vcan0 txqueuelen 1000 2>/dev/null || true
  $sudo ip link set up vcan0 2>/dev/null || return 1
  vcan0_is_up
}

if [[ $mode != uml ]] && native_vcan0; then
  exec "$@"
fi
if [[ $mode == native ]]; then
  echo "with_vcan0.sh: the kernel cannot provide vcan0 (no CONFIG_CAN?)" >&2
  exit 2
fi

# ---- User-Mode Linux path -------------------------------------------------------------
uml=${NEEDLE_UML_KERNEL:-$(command -v linux.uml || true)}
if [[ -z $uml ]]; then
  echo "with_vcan0.sh: no vcan0 and no linux.uml (apt-get install user-mode-linux)" >&2
  exit 2
fi
kver=$(ls /usr/lib/uml/modules | sort -V | tail -n 1)
moddir=/usr/lib/uml/modules/$kver/kernel

work=$(mktemp -d "${TMPDIR:-/tmp}/with_vcan0.XXXXXX")
trap 'rm -rf "$work"' EXIT
rc_file=$work/rc

{
  echo '#!/bin/bash'
  echo 'export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin'
  echo 'mount -t proc proc /proc; mount -t sysfs sysfs /sys'
  echo 'mount -t tmpfs tmpfs /dev/shm 2>/dev/null || true'
  echo 'mount -t tmpfs tmpfs /run 2>/dev/null || true'
  for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do
    echo "insmod $moddir/$m || { echo 'with_vcan0.sh: insmod $m failed' >&2; echo 3 > $rc_file; halt -f; }"
  done
  echo 'ip link set lo up'
  echo 'ip link add dev vcan0 type vcan && ip link set dev vcan0 txqueuelen 1000 && ip link set up vcan0'
  # Carry the caller's environment (minus what describes the host's terminal/session).
  export -p | grep -v -E '^declare -x (PATH|TERM|SHLVL|OLDPWD|PWD|_)=' || true
  echo "export PATH=$(printf %q "$PATH")"
  echo "cd $(printf %q "$PWD")"
  printf '('
  printf ' %q' "$@"
  printf ' ) </dev/null\n'
  echo "echo \$? > $rc_file"
  echo 'sync'
  echo 'halt -f'
} >"$work/init"
chmod +x "$work/init"

# Console output goes to our stdout; no input (works without a terminal, e.g. in CI).
"$uml" mem=${NEEDLE_UML_MEM:-384M} root=/dev/root rootfstype=hostfs rootflags=/ rw \
  init="$work/init" quiet con=null con0=null,fd:1 >"$work/console" 2>&1 </dev/null || true
# Strip UML's own chatter; keep what the command printed.
grep -v -E '^(Checking |Core dump limits|.*UML|Kernel panic|reboot: |System halted|Halt|.*random: |SELinux: |mmapper_init|Failed to initialize ubd)' "$work/console" || true

if [[ ! -s $rc_file ]]; then
  echo "with_vcan0.sh: the command did not finish inside User-Mode Linux (no exit code)" >&2
  cat "$work/console" >&2
  exit 125
fi
exit "$(cat "$rc_file")"
