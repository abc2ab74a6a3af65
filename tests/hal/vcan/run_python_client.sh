#!/usr/bin/env bash
# run_python_client.sh NODES_BINARY: starts the simulated nodes on vcan0, runs the python-can
# client against them, stops the nodes; exits with the client's exit code.
set -u
nodes=$1
here=$(cd "$(dirname "$0")" && pwd)
"$nodes" --interface vcan0 --clock lockstep --idle-exit-s 30 >/dev/null &
pid=$!
sleep 0.5
/usr/bin/python3 "$here/python_can_drive_one_joint.py"
rc=$?
kill "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
exit $rc
