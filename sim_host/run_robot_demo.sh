#!/usr/bin/env bash
# Installs dependencies, builds the host release preset's robot_demo and runs it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash toolchains/install-deps.sh
cmake --preset host-release > /dev/null
cmake --build --preset host-release --target robot_demo
./build/host-release/sim_host/robot_demo/robot_demo
