#!/usr/bin/env bash
# Style gate of the C++ sources, run first by tests/run_all.sh (it needs no build):
#   1. every tracked C++ file is as clang-format (.clang-format) writes it, no line over 100 columns;
#   2. no function body of the product code (firmware, hal, sim_host, codegen) is longer than
#      80 lines (tests/style/function_length.py); tests are exempt.
# usage: tests/style/check_style.sh        (fix the first with: clang-format -i <file>)
set -euo pipefail
cd "$(dirname "$0")/../.."

mapfile -t sources < <(git ls-files '*.cpp' '*.hpp' '*.h' '*.c')
echo "check_style: clang-format on ${#sources[@]} files"
clang-format --dry-run -Werror "${sources[@]}"
# clang-format cannot break a raw string literal: lines over the column limit are checked apart.
long_lines=$(awk 'length > 100 {print FILENAME ":" FNR ": " length " columns"}' "${sources[@]}")
if [[ -n $long_lines ]]; then
  echo "$long_lines"
  echo "check_style: lines over 100 columns (split raw strings into adjacent literals)" >&2
  exit 1
fi

mapfile -t product < <(git ls-files 'firmware/*.cpp' 'firmware/*.hpp' 'hal/*.cpp' 'hal/*.hpp' \
  'sim_host/*.cpp' 'sim_host/*.hpp' 'codegen/*.cpp' 'codegen/*.hpp')
python3 tests/style/function_length_selftest.py
echo "check_style: function length on ${#product[@]} product files"
python3 tests/style/function_length.py --max-lines 80 "${product[@]}"
echo "check_style: passed"
