#!/usr/bin/env bash
# with_vcan0.sh CMD [ARGS...]
#
# Runs CMD with a real kernel vcan0 and exits with CMD's exit code. Tries, in this order:
#   native     vcan0 exists, or `modprobe vcan` + `ip link add` make one here (root or sudo -n);
#   uml        Debian's User-Mode Linux (package user-mode-linux) with the host filesystem as
#              its root: insmods the CAN modules, raises vcan0 and runs CMD inside;
#   uml-built  a UML built for this host's CPU by uml_kernel.sh (Debian's UML panics at boot on
#              CPUs with a larger XSAVE area, e.g. AMX): built once per machine (~10 CPU-minutes)
#              into a cache folder and reused.
# Every UML boot is watched until vcan0 is up (the probe): a kernel that panics or hangs before
# that is a path that failed, not a failure of CMD, and the next path is tried.
#
# Environment:
#   NEEDLE_VCAN_MODE=auto|native|uml|uml-built  force one path (default auto: the first that works)
#   NEEDLE_UML_BUILD=auto|no   no: never build a kernel, use one only if cached (default auto)
#   NEEDLE_UML_KERNEL=FILE     Debian-style UML kernel for the uml path (default linux.uml)
#   NEEDLE_UML_MEM=384M        UML memory;  NEEDLE_UML_BOOT_TIMEOUT_S=60  probe limit
#   NEEDLE_UML_RT_PRIORITY=N   run UML at host SCHED_FIFO priority N (the real-time tests: all of
#                              UML runs on one host CPU and its 5 ms loop otherwise waits behind
#                              whatever else the host runs; the kernel's RT throttling still leaves
#                              the host 5 % of that CPU). Normal scheduling where not permitted.
#   NEEDLE_UML_CPU=N|last      pin UML's host processes to one CPU (taskset): UML traps every
#                              system call of its processes with ptrace, and that ping-pong
#                              between host CPUs cost more than the work (measured: kill test
#                              ~60-140 % of a CPU unpinned, ~35 % pinned)
#   NEEDLE_VCAN_QUIET=1        no "using ..." line
# CMD's environment and working directory are carried into UML; its exit code comes back
# through a file (UML's own exit code does not carry it).
#
# Exit codes: CMD's own; 2 usage; 77 the forced path is not available on this machine (a skip
# for ctest); 125 no path gave vcan0, or UML ended before CMD's exit code came back.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
say() { echo "with_vcan0.sh: $*" >&2; }
info() { [[ -n ${NEEDLE_VCAN_QUIET:-} ]] || say "$@"; }

if (($# == 0)); then
  echo "usage: with_vcan0.sh CMD [ARGS...]   (NEEDLE_VCAN_MODE=auto|native|uml|uml-built)" >&2
  exit 2
fi
mode=${NEEDLE_VCAN_MODE:-auto}
case $mode in auto | native | uml | uml-built) ;; *)
  say "NEEDLE_VCAN_MODE=$mode: expected auto, native, uml or uml-built"
  exit 2
  ;;
esac

skipped=()  # "path: reason" for every path that was tried and did not work
skip() {
  skipped+=("$1: $2")
  [[ $mode != auto ]] || info "$1 skipped: $2"
}

# ---- native ------------------------------------------------------------------------------------
vcan0_is_up() { ip link show vcan0 2>/dev/null | grep -q "UP"; }

# Sets $why when it fails.
native_vcan0() {
  vcan0_is_up && return 0
  local sudo="" err
  if [[ $(id -u) -ne 0 ]]; then
    sudo -n true 2>/dev/null || { why="not root and sudo -n not allowed (cannot create vcan0)"; return 1; }
    sudo="sudo -n"
  fi
  if ! err=$($sudo modprobe vcan 2>&1); then
    [[ -d /sys/module/vcan ]] || { why="the host kernel has no vcan module (modprobe vcan: ${err##*: })"; return 1; }
  fi
  if ! ip link show vcan0 >/dev/null 2>&1; then
    err=$($sudo ip link add dev vcan0 type vcan 2>&1) || { why="ip link add vcan0 failed: $err"; return 1; }
  fi
  $sudo ip link set dev vcan0 txqueuelen 1000 2>/dev/null || true
  err=$($sudo ip link set up vcan0 2>&1) || { why="ip link set up vcan0 failed: $err"; return 1; }
  vcan0_is_up || { why="vcan0 is not up"; return 1; }
}

# ---- User-Mode Linux ---------------------------------------------------------------------------
work=$(mktemp -d "${TMPDIR:-/tmp}/with_vcan0.XXXXXX")
uml_pid=""
cleanup() {
  [[ -n $uml_pid ]] && kill -KILL -- "-$uml_pid" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# The init script: mounts, vcan0, the "booted" marker (end of the probe), then CMD.
write_init() {  # write_init INIT MODULE_DIR(empty: CAN built in) CMD...
  local init=$1 moddir=$2 m
  shift 2
  {
    echo '#!/bin/bash'
    echo 'export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin'
    echo 'mount -t proc proc /proc; mount -t sysfs sysfs /sys'
    # /dev is UML's own devtmpfs: a RAM /dev/shm for captures (hostfs is slow).
    echo 'mkdir -p /dev/shm && mount -t tmpfs tmpfs /dev/shm 2>/dev/null || true'
    echo 'mount -t tmpfs tmpfs /run 2>/dev/null || true'
    if [[ -n $moddir ]]; then
      for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do
        echo "insmod $moddir/$m || { echo 'insmod $m failed' > $work/boot_error; halt -f; }"
      done
    fi
    # UML's own limit (not the host's): lets tools ask for large receive buffers (candump -r).
    echo 'echo 134217728 > /proc/sys/net/core/rmem_max 2>/dev/null || true'
    echo 'ip link set lo up'
    echo "ip link add dev vcan0 type vcan && ip link set dev vcan0 txqueuelen 1000 && ip link set up vcan0 ||"
    echo "  { echo 'ip link add vcan0 failed inside UML' > $work/boot_error; halt -f; }"
    echo "touch $work/booted"
    # Carry the caller's environment (minus what describes the host's terminal/session).
    export -p | grep -v -E '^declare -x (PATH|TERM|SHLVL|OLDPWD|PWD|_)=' || true
    echo "export PATH=$(printf %q "$PATH")"
    echo "cd $(printf %q "$PWD")"
    printf '('
    printf ' %q' "$@"
    printf ' ) </dev/null\n'
    echo "echo \$? > $work/rc"
    echo 'sync'
    echo 'halt -f'
  } >"$init"
  chmod +x "$init"
}

# UML's own chatter; what CMD printed is kept.
uml_noise='(Failed to write utmp record)|^(Checking |Core dump limits|.*UML|Kernel panic|reboot: |System halted|Halt|.*random: |SELinux: |mmapper_init|Failed to initialize ubd)'

# run_uml NAME KERNEL MODULE_DIR CMD...: sets uml_booted (1 once vcan0 was up; else the reason
# is in $why) and returns CMD's code; 125 if UML ended before CMD's exit code came back.
run_uml() {
  local name=$1 kernel=$2 moddir=$3
  shift 3
  uml_booted=0
  rm -f "$work/booted" "$work/rc" "$work/boot_error" "$work/console"
  write_init "$work/init" "$moddir" "$@"
  local t0_us=${EPOCHREALTIME/./} limit=${NEEDLE_UML_BOOT_TIMEOUT_S:-60}
  local deadline=$((SECONDS + limit))
  # Own session and process group, so that everything UML started can be stopped together.
  local rt=()
  if [[ -n ${NEEDLE_UML_RT_PRIORITY:-} ]]; then
    if chrt -f "$NEEDLE_UML_RT_PRIORITY" true 2>/dev/null; then rt=(chrt -f "$NEEDLE_UML_RT_PRIORITY")
    else info "SCHED_FIFO $NEEDLE_UML_RT_PRIORITY not permitted on the host: UML runs with normal priority"; fi
  fi
  if [[ -n ${NEEDLE_UML_CPU:-} ]]; then
    local cpu=$NEEDLE_UML_CPU
    [[ $cpu == last ]] && cpu=$(($(nproc) - 1))
    if taskset -c "$cpu" true 2>/dev/null; then rt=(taskset -c "$cpu" "${rt[@]}")
    else info "cannot pin UML to CPU $cpu: it runs on any CPU"; fi
  fi
  "${rt[@]}" setsid "$kernel" mem="${NEEDLE_UML_MEM:-384M}" root=/dev/root rootfstype=hostfs rootflags=/ rw \
    init="$work/init" quiet con=null con0=null,fd:1 >"$work/console" 2>&1 </dev/null &
  uml_pid=$!
  while [[ ! -e $work/booted ]] && kill -0 "$uml_pid" 2>/dev/null; do
    if ((SECONDS >= deadline)); then
      kill -KILL -- "-$uml_pid" 2>/dev/null || true
      break
    fi
    sleep 0.05
  done
  if [[ ! -e $work/booted ]]; then
    wait "$uml_pid" 2>/dev/null || true
    kill -KILL -- "-$uml_pid" 2>/dev/null || true  # what a panicking UML may leave behind
    uml_pid=""
    why=$(boot_failure_reason "$limit")
    return 1
  fi
  uml_booted=1
  local boot_ms=$(((${EPOCHREALTIME/./} - t0_us) / 1000))
  info "using $name ($kernel): vcan0 up after $((boot_ms / 1000)).$(printf %03d $((boot_ms % 1000))) s"
  # Stream what CMD prints while it runs.
  { tail -s 0.2 -n +1 -f --pid="$uml_pid" "$work/console" | grep --line-buffered -v -E "$uml_noise" || true; } &
  local tail_pid=$!
  wait "$uml_pid" 2>/dev/null || true
  kill -KILL -- "-$uml_pid" 2>/dev/null || true
  uml_pid=""
  wait "$tail_pid" 2>/dev/null || true
  if [[ ! -s $work/rc ]]; then
    say "$name: the command did not finish inside User-Mode Linux (no exit code); console:"
    tail -n 40 "$work/console" >&2
    return 125
  fi
  return "$(cat "$work/rc")"
}

boot_failure_reason() {
  local line
  if [[ -s $work/boot_error ]]; then
    cat "$work/boot_error"
  elif line=$(grep -m 1 -E 'ptrace set fp regs failed|failed, errno|Kernel panic' "$work/console"); then
    echo "it panicked at boot (\"${line}\")"
  elif [[ -s $work/console ]]; then
    echo "it stopped before vcan0 was up (within ${1} s); last console line: \"$(tail -n 1 "$work/console")\""
  else
    echo "it stopped before vcan0 was up (within ${1} s), printing nothing"
  fi
}

xstate_note() {
  local xs
  xs=$(bash "$here/uml_kernel.sh" xstate 2>/dev/null) || return 0
  ((xs > 2696)) && echo " (this CPU's XSAVE area is $xs bytes, Debian's UML assumes 2696)"
  return 0
}

# ---- the paths in order ------------------------------------------------------------------------
why=""
rc=0
if [[ $mode == auto || $mode == native ]]; then
  if native_vcan0; then
    info "using native vcan0 (host kernel $(uname -r))"
    trap - EXIT
    rm -rf "$work"
    exec "$@"
  fi
  skip native "$why"
fi

if [[ $mode == auto || $mode == uml ]]; then
  uml=${NEEDLE_UML_KERNEL:-$(command -v linux.uml || true)}
  kver=$(ls /usr/lib/uml/modules 2>/dev/null | sort -V | tail -n 1 || true)
  if [[ -z $uml ]]; then
    skip uml "Debian's user-mode-linux is not installed (apt-get install user-mode-linux)"
  elif [[ -z $kver ]]; then
    skip uml "no UML modules in /usr/lib/uml/modules (reinstall user-mode-linux)"
  else
    run_uml "Debian's UML" "$uml" "/usr/lib/uml/modules/$kver/kernel" "$@" && exit 0 || rc=$?
    ((uml_booted == 0)) || exit "$rc"
    skip uml "Debian's UML $kver: $why$(xstate_note)"
  fi
fi

if [[ $mode == auto || $mode == uml-built ]]; then
  if kernel=$(bash "$here/uml_kernel.sh" path 2>/dev/null); then
    :
  elif [[ ${NEEDLE_UML_BUILD:-auto} == no ]]; then
    kernel=""
    skip uml-built "no UML kernel built for this CPU yet, and NEEDLE_UML_BUILD=no forbids building one here (NEEDLE_VCAN_MODE=uml-built or hal/socketcan/uml_kernel.sh build builds it: ~10 CPU-minutes, once)"
  elif ! kernel=$(bash "$here/uml_kernel.sh" build); then
    kernel=""
    skip uml-built "building the UML kernel failed (see above)"
  fi
  if [[ -n $kernel ]]; then
    run_uml "a UML built for this CPU" "$kernel" "" "$@" && exit 0 || rc=$?
    ((uml_booted == 0)) || exit "$rc"
    skip uml-built "$kernel: $why"
  fi
fi

if [[ $mode != auto ]]; then
  say "NEEDLE_VCAN_MODE=$mode is not available on this machine: ${skipped[*]: -1}"
  exit 77
fi
say "no vcan0 on this machine; tried:"
printf '  %s\n' "${skipped[@]}" >&2
exit 125
