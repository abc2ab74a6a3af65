#!/usr/bin/env python3
"""Compares the tip figures of two runs' summary.json (two-process vs in-process, or real time vs
lockstep) and checks the first against the acceptance limits.

usage: compare_runs.py RUN_DIR REFERENCE_DIR REL_TOL
REL_TOL: a number (each figure within REL_TOL * reference + 1 nm / 1e-6 deg), or "x2" (real
time vs lockstep: each rms at most twice the reference's + 5 um / 5e-4 deg; each max within the
acceptance limits, 1 mm / 0.1 deg, since one late wake-up on a loaded host makes one spike; lost
frames reported, not gated: real time on a loaded host misses feedback deadlines).
"""
import json
import sys


def main() -> int:
    run, ref, tol = sys.argv[1], sys.argv[2], sys.argv[3]
    s = json.load(open(f"{run}/summary.json"))
    r = json.load(open(f"{ref}/summary.json"))
    failed = 0
    for key in ("tip_error_vs_reference_mm", "tip_error_vs_reference_deg", "tip_error_vs_truth_mm",
                "tip_error_vs_truth_deg"):
        for stat in ("rms", "max"):
            a, b = s[key][stat], r[key][stat]
            if tol == "x2" and stat == "rms":
                limit = 2.0 * b + (5e-3 if key.endswith("mm") else 5e-4)
                ok = a <= limit
            elif tol == "x2":
                limit = 1.0 if key.endswith("mm") else 0.1
                ok = a <= limit
            else:
                limit = float(tol) * b + (1e-6 if key.endswith("mm") else 1e-6)
                ok = abs(a - b) <= limit
            failed += not ok
            print(f"{key + ' ' + stat:34s} {a:.6f} vs {b:.6f} (limit {limit:.6f})  {'ok' if ok else 'FAIL'}")
    for name, value, want in [("insertion cycles scored", s["tip_error_vs_truth_mm"]["samples"] > 1000, True),
                              ("final state", s["supervisor_final_state"], "hold"),
                              ("final reason", s["supervisor_final_reason"], "insertion_complete"),
                              ("constraint violations", s["constraint_violations"], 0)] + (
                                 [("frames lost", s["frames_lost"], 0)] if tol != "x2" else []):
        ok = value == want
        failed += not ok
        print(f"{name:34s} {value!s:>12s}  want {want!s:<20s} {'ok' if ok else 'FAIL'}")
    if tol == "x2":
        print(f"{'frames lost':34s} {s['frames_lost']} (reported)")
    if "cycle_lateness_us_max" in s:
        print(f"{'wake-up lateness max [us]':34s} {s['cycle_lateness_us_max']:.0f} (reported); deadline misses "
              f"{s.get('deadline_misses')} (reported)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
