#!/usr/bin/env bash
# Runs the Cortex-M7 timing image (firmware/target/cortex_m7/timing_main.cpp) on QEMU's MPS2
# AN500 board with the instruction counter (-icount shift=0: 1 ns of virtual time per guest
# instruction, SysTick counts it) and gates the worst region of each kernel in Thumb-2
# instructions. The counts are deterministic: same image, same numbers.
# usage: run_timing_qemu.sh IMAGE MPC_BUDGET GP_BUDGET CONTROLLER_BUDGET CONTROLLER_LIMITS_BUDGET
set -euo pipefail
image=$1 mpc_budget=$2 gp_budget=$3 controller_budget=$4 limits_budget=$5
out=$(timeout 600 qemu-system-arm -M mps2-an500 -cpu cortex-m7 -display none -monitor none -serial none \
  -icount shift=0 -chardev stdio,id=semihosting -semihosting-config enable=on,target=native,chardev=semihosting \
  -kernel "$image" < /dev/null) || {
  echo "$out"; echo "FAIL: timing image failed (capped MPC step, rejected GP sample or controller not following)"; exit 1; }
echo "$out"
# SysTick at 25 MHz against 1 instruction per ns: 40 instructions per tick (calibrated in the image).
per_tick=$(awk '/^instructions per tick x1000/ {print $5}' <<<"$out")
if [[ -z "$per_tick" ]] || ((per_tick < 39000 || per_tick > 41000)); then
  echo "FAIL: instruction calibration $per_tick/1000 per tick, expected 40 (is -icount active?)"; exit 1
fi
status=0
for kernel in mpc_step:$mpc_budget gp_cycle:$gp_budget controller_step:$controller_budget \
    controller_limits_step:$limits_budget; do
  name=${kernel%%:*} budget=${kernel##*:}
  worst=$(awk -v n="$name" '$1 == n {print $7}' <<<"$out")
  mean=$(awk -v n="$name" '$1 == n {print $9}' <<<"$out")
  printf 'cortex-m7 %s: worst %d instructions, mean %d, budget %d (%.1f %% used)\n' "$name" "$worst" "$mean" \
    "$budget" "$(awk -v w="$worst" -v b="$budget" 'BEGIN{print 100*w/b}')"
  if ((worst > budget)); then echo "FAIL: $name worst $worst exceeds $budget"; status=1; fi
done
exit $status
