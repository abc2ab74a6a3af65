#!/usr/bin/env bash
# Fails if the bare-metal image contains (defines or references) any heap or exception symbol,
# and prints the image's flash and RAM use.
set -euo pipefail
nm_tool=$1 size_tool=$2 image=$3

forbidden='^(malloc|free|calloc|realloc|_malloc_r|_free_r|_calloc_r|_realloc_r|__cxa_throw|__cxa_allocate_exception|__cxa_begin_catch|_Znwj|_Znaj|_ZdlPv|_ZdaPv|_ZdlPvj|_ZdaPvj|_ZnwjRKSt9nothrow_t|_ZnajRKSt9nothrow_t|_ZnwjSt11align_val_t|_ZdlPvSt11align_val_t)$'
test -f "$image" || { echo "FAIL: no image at $image"; exit 1; }
found=$("$nm_tool" "$image" | awk '{print $NF}' | grep -E "$forbidden" || true)

"$size_tool" -A "$image" | awk '
  $1 ~ /^\.(vectors|text|ARM\.exidx|init_array)$/ { flash += $2 }
  $1 == ".data" { flash += $2; ram += $2 }
  $1 == ".bss" || $1 == ".stack" { ram += $2 }
  END { printf "cortex-m7 image: flash %d bytes (%.1f KiB), RAM %d bytes (%.1f KiB, incl. stack)\n", flash, flash/1024, ram, ram/1024 }'

symbols=$("$nm_tool" "$image" | wc -l)
if [[ -n "$found" ]]; then
  echo "FAIL: forbidden symbols in $image:"; echo "$found"; exit 1
fi
echo "OK: $symbols symbols, none of malloc/free/operator new/delete/__cxa_throw/__cxa_allocate_exception"
