#!/usr/bin/env bash
# vcan_path_check.sh PATH WITH_VCAN0: the ctest of one way of getting vcan0 (PATH = native, uml or
# uml-built, forced through NEEDLE_VCAN_MODE). Exits 77 (a skip, with_vcan0.sh prints why) when
# this machine lacks that path. uml-built never builds here unless NEEDLE_VCAN_MODE=uml-built is
# set by the caller: a build is ~10 CPU-minutes, and CI needs it only where Debian's UML panics
# (then the vcan_available fixture, or any vcan test, has built it already).
set -u
path=$1
wrapper=$2
if [[ $path == uml-built && ${NEEDLE_VCAN_MODE:-} != uml-built ]]; then export NEEDLE_UML_BUILD=no; fi
NEEDLE_VCAN_MODE=$path exec bash "$wrapper" bash "$(dirname "$0")/vcan_roundtrip.sh" "$path"
