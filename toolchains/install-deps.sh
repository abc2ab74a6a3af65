#!/usr/bin/env bash
# Idempotent dependency set-up for a fresh Debian bookworm machine (run as root).
# Installs only what is missing; safe to run any number of times.
#   --uml-build  also what building User-Mode Linux for this CPU needs (linux-source-6.12, flex,
#                bison, bc, libelf-dev; hal/socketcan/uml_kernel.sh). Not needed where Debian's UML
#                boots; with_vcan0.sh installs them itself when that path is needed.
set -euo pipefail
uml_build=0
for arg in "$@"; do
  case $arg in
    --uml-build) uml_build=1 ;;
    *) echo "usage: install-deps.sh [--uml-build]" >&2; exit 2 ;;
  esac
done

PACKAGES=(
  # host build
  build-essential cmake ninja-build ccache pkg-config git
  libeigen3-dev libgtest-dev libgmock-dev googletest libbenchmark-dev
  # host tools (codegen, simulator, runner)
  liblbfgspp-dev libcli11-dev nlohmann-json3-dev libfmt-dev
  # cross targets
  g++-aarch64-linux-gnu qemu-user
  gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib binutils-arm-none-eabi qemu-system-arm
  # timing budgets
  valgrind
  # style check (tests/style/check_style.sh)
  clang-format
  # coverage-guided fuzzing (libFuzzer ships with clang's runtime)
  clang libclang-rt-14-dev
  # virtual CAN (native or User-Mode Linux)
  user-mode-linux kmod iproute2 can-utils python3-can libsocketcan-dev
  # plots
  python3-matplotlib python3-numpy
  # operator display (sim_host/display): HTTP/SSE server, node for npm (uPlot, playwright-core),
  # headless Chromium for its browser test (tests/browser)
  libcpp-httplib-dev nodejs chromium
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "install-deps: installing ${missing[*]}"
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all packages present"
fi

# npm: Debian's package, unless the installed node already brings its own (NodeSource's nodejs
# ships npm and conflicts with Debian's npm package).
if ! command -v npm > /dev/null; then
  echo "install-deps: installing npm"
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends npm
fi

if ((uml_build)); then
  bash "$(dirname "$0")/../hal/socketcan/uml_kernel.sh" deps
fi
