#!/usr/bin/env python3
"""Checks a kill_controller.sh run from the simulator's own logs.

usage: check_kill.py OUT_DIR
1. The controller's heartbeat (0x77F) stops at the kill: every drive, on its own clock, leaves
   Operation enabled, takes its torque off and engages its holding brake (the fault reaction of
   sim_host/nodes/drive_node.cpp) within the consumer time (150 ms,
   hal/canopen/drive_configuration.hpp) + 100 ms of polling and scheduling slack, read from
   sim/drive_events.csv (wall clock; holding_brake and torque_off are what the drive applies to
   the joint) and sim/bus.log.
2. The restarted controller moves nothing before the enable sequence: until every drive is in
   Operation enabled again, each joint's motor torque (sim/joints.csv) is 0 with the brake
   applied, or the drive's own braking torque (|tau| <= 50 N m s/rad * |qd| + 0.5 N m).
3. SIGTERM to the restarted controller is a controlled stop: its summary says so, and every drive
   ends with its holding brake applied (sim/drive_events.csv after the signal).
Prints the figures; exits 1 on a failed check.
"""
import csv
import json
import sys

CONSUMER_S = 0.150
SLACK_S = 0.100


def candump(path):
    for line in open(path):
        ts, _, frame = line.split()
        ident, _, data = frame.partition("#")
        yield float(ts.strip("()")), int(ident, 16), bytes.fromhex(data)


def main() -> int:
    out = sys.argv[1]
    killed = float(open(f"{out}/killed_at_wall_s").read())
    restart = float(open(f"{out}/restart_at_wall_s").read())
    hb = [t for t, i, _ in candump(f"{out}/sim/bus.log") if i == 0x77F and t < restart]
    t_hb = hb[-1]
    emcy = [(t, i - 0x80, d[0] | d[1] << 8) for t, i, d in candump(f"{out}/sim/bus.log")
            if 0x81 <= i <= 0x87 and t_hb < t < restart]
    events = list(csv.DictReader(open(f"{out}/sim/drive_events.csv")))
    failed = 0
    t_fault_node = 0.0  # node time at which the last drive stopped following commands
    print(f"last controller heartbeat {t_hb - killed:+.3f} s from the kill")
    for j in range(1, 8):
        after = [e for e in events if int(e["joint"]) == j and t_hb < float(e["wall_s"]) < restart]
        off = next((e for e in after if e["follows_command"] == "0" and e["torque_off"] == "1"
                    and e["holding_brake"] == "1"), None)
        if off is None:
            print(f"A{j}: torque not off with the holding brake engaged after the heartbeat stopped  FAIL")
            failed += 1
            continue
        dt = float(off["wall_s"]) - t_hb
        t_fault_node = max(t_fault_node, float(off["t_s"]))
        ok = dt <= CONSUMER_S + SLACK_S
        failed += not ok
        codes = sorted({hex(c) for t, n, c in emcy if n == j})
        print(f"A{j}: {off['state']:<22s} torque off, holding brake engaged {dt * 1e3:6.1f} ms after the last "
              f"heartbeat (limit {(CONSUMER_S + SLACK_S) * 1e3:.0f}), EMCY {codes}  {'ok' if ok else 'FAIL'}")

    # Restart: node time of the restart and of the enable.
    later = [e for e in events if float(e["wall_s"]) >= restart]
    enabled_at = {}
    for e in later:
        if e["follows_command"] == "1" and int(e["joint"]) not in enabled_at:
            enabled_at[int(e["joint"])] = float(e["t_s"])
    if len(enabled_at) < 7:
        print(f"restart: only {len(enabled_at)} of 7 drives reached Operation enabled  FAIL")
        return 1
    t_enable = min(enabled_at.values())
    # Every SYNC the restarted controller sent before its drives were enabled (no SYNC came
    # between the kill and the restart, so these rows are the restart's).
    t_restart = t_fault_node
    rows = [r for r in csv.DictReader(open(f"{out}/sim/joints.csv")) if float(r["t_s"]) <= t_enable]
    kill_rows = [r for r in rows if float(r["t_s"]) <= t_restart]
    bad = 0
    worst_dq = 0.0
    q_kill = [float(kill_rows[-1][f"q{j}_rad"]) for j in range(1, 8)] if kill_rows else None
    for r in rows:
        if float(r["t_s"]) <= t_restart:
            continue
        brakes = int(r["brakes"])
        for j in range(1, 8):
            tau, qd = float(r[f"tau{j}_Nm"]), float(r[f"qd{j}_rad_s"])
            braked = brakes >> (j - 1) & 1
            ok = (braked and tau == 0.0) or (not braked and abs(tau) <= 50.0 * abs(qd) + 0.5)
            bad += not ok
            if q_kill:
                worst_dq = max(worst_dq, abs(float(r[f"q{j}_rad"]) - q_kill[j - 1]))
    checked = sum(1 for r in rows if float(r["t_s"]) > t_restart)
    print(f"restart: drives enabled at node time {t_enable:.3f} s; {checked} SYNCs before it checked, {bad} joint-cycles with a torque other than "
          f"brake/braking before it; largest joint motion {worst_dq:.2e} rad  {'ok' if bad == 0 else 'FAIL'}")
    failed += bad > 0 or checked == 0  # no SYNC before the enable: nothing was checked

    sigterm = float(open(f"{out}/sigterm_at_wall_s").read())
    summary = json.load(open(f"{out}/restart/summary.json"))
    braked = 0
    for j in range(1, 8):
        last = [e for e in events if int(e["joint"]) == j and float(e["wall_s"]) >= sigterm]
        braked += bool(last) and last[-1]["brake_applied"] == "1"
    ok = summary.get("exit") == "stopped by signal" and summary.get("drives_disabled_at_stop") is True and braked == 7
    failed += not ok
    print(f"SIGTERM: exit '{summary.get('exit')}', drives disabled {summary.get('drives_disabled_at_stop')}, "
          f"{braked} of 7 holding brakes applied after it  {'ok' if ok else 'FAIL'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
