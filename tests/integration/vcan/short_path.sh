#!/usr/bin/env bash
# Plans the short insertion the closed-loop tests use (test_closed_loop_short: approach 2 s,
# dwell 0.2 s, 20 mm/s): short_path.sh PLAN_PATH OUT_DIR -> OUT_DIR/path.json, OUT_DIR/intervention.json
set -euo pipefail
plan_path=$1 out=$2
root=$(cd "$(dirname "$0")/../../.." && pwd)
mkdir -p "$out"
py=/usr/bin/python3; [[ -x $py ]] || py=python3
"$py" - "$root/codegen/path/default_intervention.json" "$out/intervention.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d.update(approach_duration_s=2.0, dwell_at_entry_s=0.2, insertion_speed_m_s=0.02)
json.dump(d, open(sys.argv[2], "w"), indent=2)
PY
"$plan_path" -i "$out/intervention.json" -o "$out/path.json" > "$out/plan_path.log"
