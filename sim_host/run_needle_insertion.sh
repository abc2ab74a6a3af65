#!/usr/bin/env bash
# The main job: one command on a fresh Debian machine.
#   1. installs what is missing (toolchains/install-deps.sh; needs root or passwordless sudo),
#   2. builds the host-release preset (needle_insertion and the simulator),
#   3. runs needle_insertion on vcan0 (native vcan0 if the kernel has one, else inside
#      User-Mode Linux via hal/socketcan/with_vcan0.sh; lockstep there, UML schedules poorly),
#      predictive run then the reactive baseline (OUT/reactive/),
#   4. plots (sim_host/runner/plot_run.py): PNGs in OUT.
#
# usage: sim_host/run_needle_insertion.sh [OUT_DIR] [needle_insertion options...]
#   e.g. sim_host/run_needle_insertion.sh out --duration-s 30 --seed 2
#        NEEDLE_BUS=inproc sim_host/run_needle_insertion.sh      (no vcan0 at all)
#        NEEDLE_SKIP_DEPS=1 ...                                   (skip the package check)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-out}
[[ $# -gt 0 ]] && shift
mkdir -p "$out"
out=$(cd "$out" && pwd)
bus=${NEEDLE_BUS:-vcan0}

if [[ -z ${NEEDLE_SKIP_DEPS:-} ]]; then
  echo "== dependencies"
  if [[ $(id -u) -eq 0 ]]; then bash "$root/toolchains/install-deps.sh"
  else sudo -n bash "$root/toolchains/install-deps.sh" || echo "warning: cannot install packages (not root); continuing"; fi
fi

echo "== build (host-release)"
cd "$root"
cmake --preset host-release > "$out/configure.log" 2>&1 || { cat "$out/configure.log"; exit 1; }
build_dir=$(sed -n 's/.*"binaryDir": *"\${sourceDir}\/\([^"]*\)".*/\1/p' CMakePresets.json | head -1)
build_dir=${build_dir:-build/host-release}
[[ $build_dir == *'${presetName}'* ]] && build_dir=${build_dir//'${presetName}'/host-release}
cmake --build "$root/$build_dir" --target needle_insertion -j2
runner="$root/$build_dir/sim_host/runner/needle_insertion"

echo "== run on $bus (writes $out)"
if [[ $bus == vcan0 ]]; then
  # The plots are made outside UML (matplotlib is slow there): --no-plots inside, then plot.
  bash "$root/hal/socketcan/with_vcan0.sh" "$runner" --bus vcan0 --lockstep --out "$out" --no-plots "$@"
else
  "$runner" --bus "$bus" --lockstep --out "$out" --no-plots "$@"
fi

echo "== plots"
py=/usr/bin/python3; [[ -x $py ]] || py=python3  # Debian's python has python3-matplotlib (a pyenv shim may not)
"$py" "$root/sim_host/runner/plot_run.py" "$out"
echo "== done: $out/summary.json, $out/run.csv, $out/*.png (baseline in $out/reactive/)"
