#!/usr/bin/env bash
# Runs the Cortex-M7 self-test image on QEMU's MPS2 AN500 board; the image's semihosting exit
# status becomes this script's status.
set -euo pipefail
image=$1
timeout 240 qemu-system-arm -M mps2-an500 -cpu cortex-m7 -display none -monitor none -serial none \
  -semihosting-config enable=on,target=native -kernel "$image"
