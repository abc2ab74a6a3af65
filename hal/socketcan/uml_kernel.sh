#!/usr/bin/env bash
# uml_kernel.sh COMMAND: a User-Mode Linux kernel built for this host's CPU, cached per machine.
#
# Why: UML hard-codes the size of the host's XSAVE area (arch/x86/um/user-offsets.c,
# DEFINE_LONGS(HOST_FP_SIZE, 2696)); on a CPU whose XSAVE area is larger (AMX: 11008 bytes)
# ptrace(PTRACE_SETREGSET, NT_X86_XSTATE) refuses the smaller buffer and Debian's linux.uml
# panics at boot ("ptrace set fp regs failed, errno = 14"). This builds UML from Debian's kernel
# source with that constant set to the host's size (CPUID 0xD.0 EBX), CAN, vcan and hostfs
# built in, modules off.
#
#   uml_kernel.sh info     what this host needs: XSTATE size, source package, cache folder
#   uml_kernel.sh xstate   prints the host's XSTATE size in bytes
#   uml_kernel.sh path     prints the cached kernel for this host; exit 1 if none was built yet
#   uml_kernel.sh build    builds it unless cached (installs the packages it needs), prints its path
#   uml_kernel.sh deps     installs the packages the build needs (apt-get; root or sudo -n)
#
# Cache: $NEEDLE_UML_CACHE, else /var/cache/needle-uml if writable, else ~/.cache/needle-uml;
# one folder per <XSTATE size>-<source version>, holding linux, .config and build.log.
# A lock (flock) keeps two builds from running at once; the second waits and reuses the first.
# NEEDLE_UML_SOURCE_PKG overrides the source package (default linux-source-6.12, else 6.1);
# NEEDLE_UML_JOBS (default nproc) and NEEDLE_UML_NICE (default 10) set make -j and its niceness.
# Build time measured: ~10 CPU-minutes (README of hal/socketcan).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
say() { echo "uml_kernel.sh: $*" >&2; }

BUILD_PACKAGES=(build-essential flex bison bc libelf-dev xz-utils util-linux)

cache_root() {
  if [[ -n ${NEEDLE_UML_CACHE:-} ]]; then echo "$NEEDLE_UML_CACHE"; return; fi
  if mkdir -p /var/cache/needle-uml 2>/dev/null && [[ -w /var/cache/needle-uml ]]; then
    echo /var/cache/needle-uml
  else
    echo "${XDG_CACHE_HOME:-$HOME/.cache}/needle-uml"
  fi
}

# CPUID 0xD.0 EBX, read by a tiny C program (compiled once into the cache folder).
host_xstate_size() {
  local root prog
  root=$(cache_root)
  mkdir -p "$root"
  prog=$root/host_xstate_size
  if [[ ! -x $prog || $here/host_xstate_size.c -nt $prog ]]; then
    command -v cc >/dev/null || { say "no C compiler (apt-get install build-essential)"; return 1; }
    cc -O2 -o "$prog.tmp.$$" "$here/host_xstate_size.c" && mv -f "$prog.tmp.$$" "$prog"
  fi
  "$prog"
}

# The source package: the first one apt offers (installed or installable).
source_package() {
  if [[ -n ${NEEDLE_UML_SOURCE_PKG:-} ]]; then echo "$NEEDLE_UML_SOURCE_PKG"; return; fi
  local p
  for p in linux-source-6.12 linux-source-6.1; do
    if dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then echo "$p"; return; fi
  done
  for p in linux-source-6.12 linux-source-6.1; do
    if apt-cache policy "$p" 2>/dev/null | grep -q "Candidate: [0-9]"; then echo "$p"; return; fi
  done
  say "apt offers neither linux-source-6.12 nor linux-source-6.1 (check /etc/apt/sources.list*)"
  return 1
}

apt_install() {
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  ((${#missing[@]})) || return 0
  local sudo=""
  if [[ $(id -u) -ne 0 ]]; then
    sudo="sudo -n"
    $sudo true 2>/dev/null || { say "need root to install: ${missing[*]}"; return 1; }
  fi
  say "installing ${missing[*]}"
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}" >&2 ||
    { DEBIAN_FRONTEND=noninteractive $sudo apt-get update -q >&2 &&
      DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}" >&2; }
}

# A built kernel for this XSTATE size, whatever the source version (the newest if several);
# also one that root built into /var/cache/needle-uml when we are not root.
cached_kernel() {
  local xs root k
  xs=$(host_xstate_size) || return 1
  for root in "$(cache_root)" /var/cache/needle-uml; do
    k=$(ls -d "$root/$xs"-*/linux 2>/dev/null | sort -V | tail -n 1 || true)
    if [[ -n $k && -x $k ]]; then echo "$k"; return 0; fi
    [[ -z ${NEEDLE_UML_CACHE:-} ]] || return 1
  done
  return 1
}

# Unpacks the source, patches the constant, configures and builds into $1 (a fresh folder).
build_into() {
  local dir=$1 xs=$2 pkg=$3 tarball src
  tarball=$(dpkg -L "$pkg" | grep -E '/usr/src/linux-source-.*\.tar\.(xz|bz2|gz)$' | head -n 1)
  [[ -n $tarball ]] || { say "$pkg holds no /usr/src tarball"; return 1; }
  say "unpacking $tarball"
  tar -xf "$tarball" -C "$dir"
  src=$(find "$dir" -mindepth 1 -maxdepth 1 -type d | head -n 1)
  local offsets=$src/arch/x86/um/user-offsets.c
  grep -q 'DEFINE_LONGS(HOST_FP_SIZE, 2696);' "$offsets" ||
    { say "$offsets: the line DEFINE_LONGS(HOST_FP_SIZE, 2696) is not there; this source is not supported"; return 1; }
  sed -i "s/DEFINE_LONGS(HOST_FP_SIZE, 2696);/DEFINE_LONGS(HOST_FP_SIZE, $xs);/" "$offsets"
  grep -q "DEFINE_LONGS(HOST_FP_SIZE, $xs);" "$offsets"
  (
    cd "$src"
    make ARCH=um defconfig
    scripts/config --enable CAN --enable CAN_RAW --enable CAN_DEV --enable CAN_VCAN --enable HOSTFS \
      --disable MODULES --set-val KERNEL_STACK_ORDER 3
    make ARCH=um olddefconfig
    for opt in CAN CAN_RAW CAN_DEV CAN_VCAN HOSTFS; do
      grep -q "^CONFIG_$opt=y" .config || { echo "CONFIG_$opt is not built in after olddefconfig" >&2; exit 1; }
    done
    nice -n "${NEEDLE_UML_NICE:-10}" make ARCH=um -j"${NEEDLE_UML_JOBS:-$(nproc)}" linux
  )
  cp "$src/linux" "$dir/linux.new"
  cp "$src/.config" "$dir/config"
  rm -rf "$src"
}

build() {
  local k
  if k=$(cached_kernel); then echo "$k"; return 0; fi
  apt_install "${BUILD_PACKAGES[@]}"
  local xs root pkg ver key
  xs=$(host_xstate_size)
  if ((xs % 8 != 0 || xs < 832)); then
    say "XSTATE size $xs bytes is not a multiple of 8 or below 832: not supported"; return 1
  fi
  pkg=$(source_package)
  apt_install "$pkg"
  ver=$(dpkg-query -W -f='${Version}' "$pkg")
  root=$(cache_root)
  mkdir -p "$root"
  exec 9>"$root/.lock"
  if ! flock -n 9; then
    say "another run is building: waiting for the lock $root/.lock"
    flock -w 3600 9 || { say "build lock not free after 1 h"; return 1; }
  fi
  if k=$(cached_kernel); then echo "$k"; return 0; fi  # another run built it meanwhile
  key=$xs-$ver
  local dir=$root/$key
  rm -rf "$dir.build"
  mkdir -p "$dir.build"
  say "building UML ($pkg $ver, HOST_FP_SIZE $xs bytes) into $dir: ~10 CPU-minutes, log $dir.build/build.log"
  local t0=$SECONDS
  local rc=0
  set +e
  (set -e; build_into "$dir.build" "$xs" "$pkg") >"$dir.build/build.log" 2>&1
  rc=$?
  set -e
  if ((rc != 0)); then
    say "build failed; last lines of $dir.build/build.log:"
    tail -n 30 "$dir.build/build.log" >&2
    return 1
  fi
  echo "built in $((SECONDS - t0)) s wall on $(nproc) CPUs; $pkg $ver; HOST_FP_SIZE $xs" >>"$dir.build/build.log"
  rm -rf "$dir"
  mv "$dir.build" "$dir"
  mv "$dir/linux.new" "$dir/linux"
  say "built $dir/linux in $((SECONDS - t0)) s"
  echo "$dir/linux"
}

case ${1:-} in
  info)
    echo "host XSTATE size (CPUID 0xD.0 EBX): $(host_xstate_size) bytes (Debian's UML assumes 2696)"
    echo "source package: $(source_package || echo none)"
    echo "cache: $(cache_root)"
    echo "cached kernel: $(cached_kernel || echo none)"
    ;;
  path) cached_kernel ;;
  xstate) host_xstate_size ;;
  build) build ;;
  deps) apt_install "${BUILD_PACKAGES[@]}" "$(source_package)" ;;
  *)
    echo "usage: uml_kernel.sh info|path|build|xstate|deps" >&2
    exit 2
    ;;
esac
