#!/usr/bin/env bash
# The acceptance run: the default scenario, lockstep, on vcan0 (run inside with_vcan0.sh),
# predictive then reactive baseline, checked by check_summary.py.
# usage: closed_loop_vcan.sh NEEDLE_INSERTION OUT_DIR
set -euo pipefail
runner=$1
out=$2
rm -rf "$out"
mkdir -p "$out"
"$runner" --bus vcan0 --lockstep --out "$out" --no-plots --quiet
py=/usr/bin/python3; [[ -x $py ]] || py=python3
"$py" "$(dirname "$0")/check_summary.py" "$out"
