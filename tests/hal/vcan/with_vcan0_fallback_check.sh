#!/usr/bin/env bash
# with_vcan0_fallback_check.sh WITH_VCAN0: with_vcan0.sh's choice of path and its exit codes,
# with stand-in kernels for Debian's UML: one that prints the AMX panic and dies, one that hangs.
#   - a panic or hang before vcan0 is up is a skipped path (77 when forced), said with its reason,
#     and the hang is cut by NEEDLE_UML_BOOT_TIMEOUT_S;
#   - with Debian's UML panicking, auto mode falls through to a cached UML built for this CPU
#     (checked where one is cached), else ends with 125 and the list of reasons;
#   - CMD's own exit code comes back; usage errors are 2.
set -u
wrapper=$1
# This test sets the modes itself; the caller's choices would change what it checks.
unset NEEDLE_VCAN_MODE NEEDLE_UML_BUILD NEEDLE_UML_KERNEL NEEDLE_UML_CACHE NEEDLE_UML_BOOT_TIMEOUT_S NEEDLE_VCAN_QUIET
here=$(cd "$(dirname "$0")" && pwd)
fail() { echo "with_vcan0_fallback_check: $*" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '#!/bin/sh\necho "userspace - ptrace set fp regs failed, errno = 14"\necho "Kernel panic - not syncing: Attempted to kill init!"\nexit 134\n' > "$tmp/panic"
printf '#!/bin/sh\necho "booting"\nexec sleep 600\n' > "$tmp/hang"
chmod +x "$tmp/panic" "$tmp/hang"

run() {  # run EXPECTED_RC ENV... -- CMD...: runs with_vcan0.sh, its stderr in $tmp/err
  local want=$1 envs=()
  shift
  while [[ $1 != -- ]]; do envs+=("$1"); shift; done
  shift
  env "${envs[@]}" bash "$wrapper" "$@" > "$tmp/out" 2> "$tmp/err"
  local rc=$?
  ((rc == want)) || fail "${envs[*]} $*: exit $rc, expected $want; stderr: $(cat "$tmp/err")"
}

run 2 --
grep -q "usage" "$tmp/err" || fail "no usage line: $(cat "$tmp/err")"
run 2 NEEDLE_VCAN_MODE=bogus -- true

run 77 NEEDLE_VCAN_MODE=uml NEEDLE_UML_KERNEL="$tmp/panic" -- true
grep -q 'uml: .*panicked at boot ("userspace - ptrace set fp regs failed, errno = 14")' "$tmp/err" ||
  fail "the panic is not named: $(cat "$tmp/err")"

t0=$SECONDS
run 77 NEEDLE_VCAN_MODE=uml NEEDLE_UML_KERNEL="$tmp/hang" NEEDLE_UML_BOOT_TIMEOUT_S=2 -- true
((SECONDS - t0 <= 10)) || fail "a hanging boot was cut after $((SECONDS - t0)) s, limit 2 s"
grep -q 'stopped before vcan0 was up (within 2 s); last console line: "booting"' "$tmp/err" ||
  fail "the hang is not named: $(cat "$tmp/err")"

if NEEDLE_VCAN_QUIET=1 NEEDLE_VCAN_MODE=native bash "$wrapper" true 2>/dev/null; then
  echo "native vcan0 works here: auto mode never reaches UML, fall-through cases not run"
else
  run 125 NEEDLE_UML_KERNEL="$tmp/panic" NEEDLE_UML_BUILD=no NEEDLE_UML_CACHE="$tmp/empty_cache" -- true
  for p in native uml uml-built; do grep -q "^  $p: " "$tmp/err" || fail "no reason for $p: $(cat "$tmp/err")"; done
  if bash "$here/../../../hal/socketcan/uml_kernel.sh" path > /dev/null 2>&1; then
    run 0 NEEDLE_UML_KERNEL="$tmp/panic" NEEDLE_UML_BUILD=no -- sh -c 'test ! -e /proc/modules'
    grep -q "uml skipped: .*panicked at boot" "$tmp/err" && grep -q "using a UML built for this CPU" "$tmp/err" ||
      fail "no fall-through to the built UML: $(cat "$tmp/err")"
    echo "Debian's UML panicking: auto mode used the built UML"
  else
    echo "no UML built for this CPU is cached: fall-through to it not checked"
  fi
fi

run 42 -- sh -c 'exit 42'
grep -q "using " "$tmp/err" || fail "no 'using ...' line: $(cat "$tmp/err")"
echo "with_vcan0_fallback_check: ok ($(grep "using " "$tmp/err"))"
