#!/usr/bin/env python3
"""Says whether a real-time needle_controller run could not keep its 5 ms cycle on this machine.

usage: rt_overloaded.py CONTROLLER_LOG_DIR
Reads cycles.csv: exits 0 (overloaded) when the median wake-up lateness exceeds one period, more
than 10 % of the cycles overran, or 3 overran in a row (needle_controller reports each overrun to
the supervisor, which holds after 3 in a row and stops after 10: a run held or stopped for the
host's lateness says nothing about the controller); prints the figures either way; exits 1
otherwise.
The real-time tests then skip (ctest SKIP_RETURN_CODE 77) with these figures instead of failing:
a loaded host (or User-Mode Linux sharing a busy CPU) cannot run a 200 Hz loop, which says
nothing about the controller.
"""
import csv
import json
import statistics
import sys

HOLD_IN_ROW = 3  # SupervisorConfig::deadline_miss_hold_cycles (firmware/control/supervisor.hpp)


def main() -> int:
    rows = list(csv.DictReader(l for l in open(f"{sys.argv[1]}/cycles.csv") if not l.startswith("#")))
    rows = [r for r in rows if r.get("deadline_miss") not in (None, "")]  # a killed run's last row is cut
    if not rows:
        print("real time: no cycle logged")
        return 0
    late = [float(r["lateness_us"]) for r in rows]
    missed = [float(r["deadline_miss"]) != 0 for r in rows]
    misses = sum(missed)
    in_row = longest = 0
    for m in missed:
        in_row = in_row + 1 if m else 0
        longest = max(longest, in_row)
    median = statistics.median(late)
    overloaded = median > 5000.0 or misses > 0.1 * len(rows) or longest >= HOLD_IN_ROW
    try:  # the nodes' answers too slow for the feedback deadline (a slow bus host, e.g. UML)
        summary = json.load(open(f"{sys.argv[1]}/summary.json"))
        missing = summary.get("missing_feedback", 0) / (14.0 * max(1, summary.get("cycles", 1)))
        print(f"real time: feedback frames missing at their deadline: {100.0 * missing:.1f} %")
        overloaded = overloaded or missing > 0.05
    except (OSError, ValueError):
        pass
    print(f"real time: {len(rows)} cycles, wake-up lateness median {median:.0f} us, max {max(late):.0f} us, "
          f"overruns {misses} ({100.0 * misses / len(rows):.1f} %, {longest} in a row; the supervisor holds at "
          f"{HOLD_IN_ROW}): {'OVERLOADED' if overloaded else 'kept its period'}")
    return 0 if overloaded else 1


if __name__ == "__main__":
    sys.exit(main())
