#!/usr/bin/env bash
# Runs one libFuzzer target for a bounded time on a scratch copy of its seed corpus and prints a
# one-line summary (executions, coverage, corpus size). Exit status: 0 when the fuzzer found
# nothing, non-zero on a crash, leak, UB report, timeout, out-of-memory or invariant violation
# (the reproducer is kept under the artifact directory).
#
#   tests/fuzz/run_fuzz.sh [--binary PATH] [--build DIR] [--artifacts DIR] [--keep-corpus DIR]
#                          TARGET SECONDS [extra libFuzzer flags...]
#
# TARGET is one of can_frames, trace, param_file, gp_parameters, scenario. The binary defaults to
# <build>/tests/fuzz/fuzz_TARGET with <build> = build/fuzz. --keep-corpus DIR starts from DIR as
# well as the seeds and leaves the grown corpus in DIR (for long runs that resume).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "${here}/../.." && pwd)"
binary=""
build="${repo}/build/fuzz"
artifacts=""
keep=""
while [[ $# -gt 0 && "$1" == --* ]]; do
  case "$1" in
    --binary) binary="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --artifacts) artifacts="$2"; shift 2 ;;
    --keep-corpus) keep="$2"; shift 2 ;;
    *) echo "run_fuzz.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
if [[ $# -lt 2 ]]; then
  sed -n '2,14p' "$0" >&2
  exit 2
fi
target="$1"
seconds="$2"
shift 2
binary="${binary:-${build}/tests/fuzz/fuzz_${target}}"
artifacts="${artifacts:-${build}/tests/fuzz/artifacts/${target}}"
seeds="${here}/corpus/${target}"
dict="${here}/dict/${target}.dict"

[[ -x "${binary}" ]] || { echo "run_fuzz.sh: no fuzzer at ${binary} (configure with -DNEEDLE_FUZZ=ON, clang)" >&2; exit 2; }
[[ -d "${seeds}" ]] || { echo "run_fuzz.sh: no seed corpus ${seeds}" >&2; exit 2; }

work="$(mktemp -d "${TMPDIR:-/tmp}/needle-fuzz-${target}.XXXXXX")"
trap 'rm -rf "${work}"' EXIT
mkdir -p "${work}/corpus" "${artifacts}"
cp "${seeds}"/* "${work}/corpus/"
if [[ -n "${keep}" && -d "${keep}" ]]; then cp "${keep}"/* "${work}/corpus/" 2>/dev/null || true; fi
seed_count="$(ls "${work}/corpus" | wc -l)"

flags=(-max_total_time="${seconds}" -rss_limit_mb=2048 -timeout=5 -print_final_stats=1
       -artifact_prefix="${artifacts}/")
[[ -f "${dict}" ]] && flags+=(-dict="${dict}")

# UB reports abort (the build uses -fno-sanitize-recover); leaks are checked at every input.
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:allocator_may_return_null=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

set +e
"${binary}" "${flags[@]}" "$@" "${work}/corpus" 2>&1 | tee "${work}/log"
status=${PIPESTATUS[0]}
set -e

done_line="$(grep -E '^#[0-9]+[[:space:]]+DONE' "${work}/log" | tail -n 1 || true)"
last_line="${done_line:-$(grep -E '^#[0-9]+' "${work}/log" | tail -n 1 || true)}"
execs="$(sed -nE 's/^stat::number_of_executed_units:[[:space:]]*([0-9]+).*/\1/p' "${work}/log" | tail -n 1)"
[[ -n "${execs}" ]] || execs="$(sed -nE 's/^#([0-9]+).*/\1/p' <<<"${last_line}")"
cov="$(sed -nE 's/.*cov: ([0-9]+).*/\1/p' <<<"${last_line}")"
ft="$(sed -nE 's/.* ft: ([0-9]+).*/\1/p' <<<"${last_line}")"
corp="$(sed -nE 's/.* corp: ([0-9]+\/[0-9]+[a-zA-Z]*).*/\1/p' <<<"${last_line}")"
rate="$(sed -nE 's/.* exec\/s: ([0-9]+).*/\1/p' <<<"${last_line}")"
corpus_files="$(ls "${work}/corpus" | wc -l)"

if [[ -n "${keep}" ]]; then
  mkdir -p "${keep}"
  cp "${work}/corpus"/* "${keep}/"
fi

verdict="ok"
[[ "${status}" -eq 0 && -n "${done_line}" ]] || verdict="FAILED (exit ${status}; reproducer in ${artifacts})"
echo "FUZZ SUMMARY ${target}: ${verdict}; ${seconds} s, executions ${execs:-?} (${rate:-?} exec/s), cov ${cov:-?}, ft ${ft:-?}, corpus ${corp:-?} (${seed_count} seeds -> ${corpus_files} files)"
[[ "${verdict}" == "ok" ]]
