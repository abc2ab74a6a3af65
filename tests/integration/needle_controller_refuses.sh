#!/usr/bin/env bash
# needle_controller refuses bad input with a clear message and a non-zero exit code, before it
# touches the bus: a truncated path file, a GP parameter file that is not one, a path file whose
# CRC does not match an edit, missing required options, and an interface that cannot be opened.
# usage: needle_controller_refuses.sh BIN_DIR GP_FILE OUT_DIR
set -uo pipefail
bin=$1 gp=$2 out=$3
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$out"; mkdir -p "$out"
bash "$here/vcan/short_path.sh" "$bin/codegen/path/plan_path" "$out" || exit 1
ctl="$bin/hal/app/needle_controller"
head -c 20000 "$out/path.json" > "$out/truncated_path.json"
sed '0,/"sample_period_s": *[0-9.e-]*/s//"sample_period_s": 0.006/' "$out/path.json" > "$out/edited_path.json"
echo '{"format": "needle-gp-parameters"}' > "$out/bad_gp.json"
failed=0
expect() {  # expect CODE PATTERN ARGS...
  local code=$1 pattern=$2; shift 2
  "$ctl" "$@" > "$out/stdout" 2> "$out/stderr"
  local rc=$?
  if [[ $rc -eq $code ]] && grep -q "$pattern" "$out/stderr"; then
    echo "ok   exit $rc: $(head -1 "$out/stderr")"
  else
    echo "FAIL exit $rc (want $code, message /$pattern/): $(cat "$out/stderr")"; failed=1
  fi
}
common=(--target-abc-deg 0 8 180 --log-dir "$out/log" --interface vcan0)
expect 1 "path file .* refused" --gp-params "$gp" --path "$out/truncated_path.json" "${common[@]}"
expect 1 "path file .* refused" --gp-params "$gp" --path "$out/edited_path.json" "${common[@]}"
expect 1 "GP parameter file .* refused" --gp-params "$out/bad_gp.json" --path "$out/path.json" "${common[@]}"
expect 1 "are required" --gp-params "$gp" --path "$out/path.json" --log-dir "$out/log"
expect 2 "cannot open nocan9" --gp-params "$gp" --path "$out/path.json" --target-abc-deg 0 8 180 --log-dir "$out/log" \
  --interface nocan9
exit $failed
