#!/usr/bin/env python3
"""check_kill.py on logs made here, so that its rules are exercised where the kill test itself
skips (a host that cannot run the 5 ms loop): a run that obeys every rule passes, and each
broken rule fails it (torque off but no holding brake, too late, torque before the enable,
no controlled stop).

usage: test_check_kill.py   (exits 1 if check_kill.py passes a bad run or fails the good one)
"""
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
KILL_WALL_S = 1000.0


def write_run(out, fault_delay_s=0.060, holding_brake=1, torque_before_enable=0.0, exit_text="stopped by signal"):
    os.makedirs(f"{out}/sim")
    os.makedirs(f"{out}/restart")
    restart, sigterm = KILL_WALL_S + 1.0, KILL_WALL_S + 5.0
    for name, t in (("killed_at_wall_s", KILL_WALL_S), ("restart_at_wall_s", restart), ("sigterm_at_wall_s", sigterm)):
        open(f"{out}/{name}", "w").write(f"{t}\n")
    t_hb = KILL_WALL_S - 0.040  # the controller's last heartbeat before the kill
    with open(f"{out}/sim/bus.log", "w") as f:
        for k in range(5):
            f.write(f"({t_hb - 0.1 * (4 - k):.6f}) vcan0 77F#05\n")
        f.write(f"({t_hb + fault_delay_s:.6f}) vcan0 081#308100000000000000\n")  # EMCY heartbeat error
        f.write(f"({restart + 0.5:.6f}) vcan0 77F#05\n")
    with open(f"{out}/sim/drive_events.csv", "w") as f:
        f.write("t_s,wall_s,joint,state,follows_command,braking,brake_applied,holding_brake,torque_off\n")
        for j in range(1, 8):
            f.write(f"0.5,{KILL_WALL_S - 5:.6f},{j},operation enabled,1,0,0,0,0\n")
            f.write(f"1.0,{t_hb + fault_delay_s:.6f},{j},fault reaction active,0,1,0,{holding_brake},1\n")
            f.write(f"1.1,{t_hb + fault_delay_s + 0.01:.6f},{j},fault,0,0,{holding_brake},{holding_brake},1\n")
            f.write(f"2.0,{restart + 1.0:.6f},{j},operation enabled,1,0,0,0,0\n")
            f.write(f"3.0,{sigterm + 0.1:.6f},{j},switch on disabled,0,0,1,1,1\n")
    with open(f"{out}/sim/joints.csv", "w") as f:
        cols = [f"q{j}_rad" for j in range(1, 8)] + [f"qd{j}_rad_s" for j in range(1, 8)] + [f"tau{j}_Nm" for j in range(1, 8)]
        f.write("t_s," + ",".join(cols) + ",brakes\n")
        for k in range(20):
            t = 0.95 + 0.05 * k  # up to the enable at node time 2.0
            tau = torque_before_enable if t > 1.5 else 0.0
            f.write(f"{t:.3f}," + ",".join(["0.1"] * 7 + ["0.0"] * 7 + [str(tau)] * 7) + ",127\n")
    json.dump({"exit": exit_text, "drives_disabled_at_stop": True}, open(f"{out}/restart/summary.json", "w"))


def check(**bad):
    with tempfile.TemporaryDirectory() as d:
        write_run(f"{d}/run", **bad)
        r = subprocess.run([sys.executable, f"{HERE}/check_kill.py", f"{d}/run"], capture_output=True, text=True)
        return r.returncode, r.stdout


def main() -> int:
    cases = [
        ("obeys every rule", {}, 0),
        ("torque off, holding brake not engaged", {"holding_brake": 0}, 1),
        ("fault 300 ms after the last heartbeat", {"fault_delay_s": 0.300}, 1),
        ("5 N m before the enable with the brake applied", {"torque_before_enable": 5.0}, 1),
        ("restart ended in a fault stop", {"exit_text": "fault stop: deadline_miss"}, 1),
    ]
    failed = 0
    for name, bad, expected in cases:
        rc, text = check(**bad)
        ok = rc == expected
        failed += not ok
        print(f"{name:<48s} check_kill.py exit {rc} (expected {expected})  {'ok' if ok else 'FAIL'}")
        if not ok:
            print(text)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
