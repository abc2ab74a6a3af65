#!/usr/bin/env bash
# The main job: one command on a fresh Debian machine.
#   1. installs what is missing (toolchains/install-deps.sh; needs root or passwordless sudo),
#   2. builds the host-release preset (lbr_sim, needle_controller, gp_fit, plan_path, score_run),
#   3. plans the path (plan_path, 10 cm at 10 mm/s) -> OUT/path.json,
#   4. on vcan0 (native vcan0 if the kernel has one, else inside User-Mode Linux via
#      hal/socketcan/with_vcan0.sh), two processes: the simulator lbr_sim and the product
#      needle_controller: record the tracker, gp_fit, then the predictive insertion and the
#      reactive baseline at once, each in its own UML instance (one after the other on a native
#      vcan0) (sim_host/runner/main_job_vcan.sh); lockstep by default,
#   5. scores both runs from the two processes' logs (score_run) and plots (plot_run.py).
# Prints each stage's wall and CPU time (a loaded host stretches the former).
#
# usage: sim_host/run_needle_insertion.sh [OUT_DIR]
#   NEEDLE_CLOCK=realtime ...      the simulator and the controller on the wall clock
#   NEEDLE_BUS=inproc ...          no vcan0 at all: the in-process runner needle_insertion instead
#   NEEDLE_SKIP_DEPS=1 ...         skip the package check
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-out}
[[ $# -gt 0 ]] && shift
mkdir -p "$out"
out=$(cd "$out" && pwd)
bus=${NEEDLE_BUS:-vcan0}
clock=${NEEDLE_CLOCK:-lockstep}
start_s=$SECONDS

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
bin="$root/$build_dir"
py=/usr/bin/python3; [[ -x $py ]] || py=python3  # Debian's python has python3-matplotlib (a pyenv shim may not)

if [[ $bus != vcan0 ]]; then
  cmake --build "$bin" --target needle_insertion -j2
  echo "== in-process run on $bus (writes $out)"
  "$bin/sim_host/runner/needle_insertion" --bus "$bus" --lockstep --out "$out" --no-plots "$@"
  "$py" "$root/sim_host/runner/plot_run.py" "$out"
  exit 0
fi

cmake --build "$bin" --target lbr_sim needle_controller gp_fit plan_path score_run -j2
run_start_s=$SECONDS
echo "== plan the path"
"$py" - "$root/codegen/path/default_intervention.json" "$out/intervention.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["insertion_speed_m_s"] = 0.01  # 10 cm in 10 s
json.dump(d, open(sys.argv[2], "w"), indent=2)
PY
"$bin/codegen/path/plan_path" -i "$out/intervention.json" -o "$out/path.json" > "$out/plan_path.log"
tail -1 "$out/plan_path.log"

# Each stage's wall time and its processes' CPU time (user + system, all children; what a loaded
# host stretches is the former), printed as it ends and again at the end.
stages=()
stage_start_s=$SECONDS
children_cpu_s() {  # sets cpu_s (`times` in this shell: a subshell would see only its own children)
  times > "$out/.times"
  cpu_s=$(tail -1 "$out/.times" | awk '{ t = 0; for (i = 1; i <= 2; ++i) { split($i, a, /[ms]/); t += a[1] * 60 + a[2] } printf "%.0f", t }')
}
children_cpu_s; stage_cpu_s=$cpu_s
stage_done() {
  children_cpu_s
  stages+=("$1 $((SECONDS - stage_start_s)) s (CPU $((cpu_s - stage_cpu_s)) s)")
  echo "   ($1: $((SECONDS - stage_start_s)) s, CPU $((cpu_s - stage_cpu_s)) s)"
  stage_start_s=$SECONDS stage_cpu_s=$cpu_s
}
stage_done "plan"

echo "== two processes on vcan0 ($clock): record the tracker"
# The path with_vcan0.sh found here (native, uml, uml-built) is kept for the later steps: no
# second probe of a path that does not work on this machine.
bash "$root/hal/socketcan/with_vcan0.sh" bash "$root/sim_host/runner/main_job_vcan.sh" "$bin" "$out" "$clock" record \
  2> >(tee "$out/with_vcan0_record.err" >&2)
vcan_mode=$(sed -n -e "s/^with_vcan0.sh: using native .*/native/p" -e "s/^with_vcan0.sh: using Debian's UML .*/uml/p" \
  -e "s/^with_vcan0.sh: using a UML built .*/uml-built/p" "$out/with_vcan0_record.err" | head -1)
[[ -n $vcan_mode && -z ${NEEDLE_VCAN_MODE:-} ]] && export NEEDLE_VCAN_MODE=$vcan_mode
stage_done "record"
echo "== fit the GP (gp_fit)"
# Two optimiser starts, not gp_fit's 4: on the recorded trace every axis's best LML came from the
# first start, the same with 2 or 4 (measured), at half the time (34 s -> ~17 s).
"$bin/codegen/gp/gp_fit" --trace "$out/preop/trace.csv" --out "$out/gp_parameters.json" \
  --starts "${NEEDLE_GP_STARTS:-2}" > "$out/preop/gp_fit.log"
grep -E "^(wrote|verdict)" "$out/preop/gp_fit.log" || true
grep -q "^verdict: NOT usable" "$out/preop/gp_fit.log" && { echo "the GP fit is not usable: stopping"; exit 1; }
stage_done "gp_fit"
insertion() {  # insertion VARIANT: one two-process run, in its own with_vcan0.sh (its own bus)
  bash "$root/hal/socketcan/with_vcan0.sh" bash "$root/sim_host/runner/main_job_vcan.sh" "$bin" "$out" "$clock" "$1"
}
if [[ ${NEEDLE_VCAN_MODE:-} == native ]]; then
  # One host vcan0: the two runs one after the other.
  echo "== two processes on vcan0 ($clock): the insertion, predictive then reactive"
  insertion predictive
  insertion reactive
else
  # User-Mode Linux is one CPU per instance: the two runs in two instances, each with its own
  # vcan0, use both of the host's cores. Their lines are prefixed with the variant.
  echo "== two processes on vcan0 ($clock): the insertion, predictive and reactive at once (two UML instances)"
  insertion predictive > >(sed -u 's/^/[predictive] /') 2>&1 &
  pred_pid=$!
  insertion reactive > >(sed -u 's/^/[reactive] /') 2>&1 &
  reac_pid=$!
  rc=0
  wait $pred_pid || rc=$?
  wait $reac_pid || rc=$?
  ((rc == 0)) || { echo "an insertion run failed (exit $rc)"; exit "$rc"; }
fi
stage_done "insertions"

echo "== score and plot"
"$bin/sim_host/runner/score_run" --controller-log "$out/runs/reactive/controller" --sim-log "$out/runs/reactive/sim" \
  --path "$out/path.json" --out "$out/reactive"
"$bin/sim_host/runner/score_run" --controller-log "$out/runs/predictive/controller" --sim-log "$out/runs/predictive/sim" \
  --path "$out/path.json" --out "$out" --baseline "$out/reactive"
stage_done "score"
"$py" "$root/sim_host/runner/plot_run.py" "$out"
stage_done "plot"
echo "== done in $((SECONDS - run_start_s)) s after the build: $out/summary.json, $out/run.csv, $out/*.png" \
     "(baseline in $out/reactive/; logs in $out/runs/)"
rm -f "$out/.times"
echo "   stages: $(IFS=,; echo "${stages[*]}" | sed 's/,/, /g'); load $(cut -d' ' -f1-3 /proc/loadavg)"
