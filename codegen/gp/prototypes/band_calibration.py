#!/usr/bin/python3
"""Band calibration prototype (firmware/gp/README.md, "Band"): the model's own +-2 sd band
(latent + noise variance) scaled by the forgotten mean of z^2 = (error / sd)^2 over the errors
already known (a prediction made at t is known at t + H), exponential memory tau, clamped.
Coverage per trace and axis, from
   gp_eval --trace-dir tests/data/real_traces --horizon-ms 150 --horizon-ms 300 --fit-s 60 --band-csv band.csv
   band_calibration.py band.csv
(column sd_model: the model's own sd). Debian's python3-numpy: run with /usr/bin/python3."""
import collections
import csv
import sys

import numpy as np


def load(path):
    rows = collections.defaultdict(list)
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            key = (r["trace"], int(float(r["horizon_ms"])), r["axis"])
            rows[key].append((float(r["t_s"]), float(r["error"]), float(r["sd_model"])))
    return rows


def coverage(t, e, sd, h_s, tau, floor, cap, min_weight):
    """Fraction of |e| <= 2 sd sqrt(scale), the scale from the errors known before each time."""
    z2 = (e / sd) ** 2
    s = w = 0.0
    last = None
    j = 0
    inside = 0
    for i in range(len(t)):
        while j < len(t) and t[j] + h_s <= t[i]:
            if last is not None:
                d = np.exp(-(t[j] + h_s - last) / tau)
                s, w = s * d, w * d
            last = t[j] + h_s
            s, w = s + z2[j], w + 1.0
            j += 1
        scale = min(max(s / w, floor), cap) if w >= min_weight else 1.0
        inside += abs(e[i]) <= 2.0 * sd[i] * np.sqrt(scale)
    return inside / len(t)


def main():
    rows = load(sys.argv[1])
    for h in sorted({k[1] for k in rows}):
        keys = [k for k in rows if k[1] == h]
        raw = np.array([np.mean(np.abs(np.array(rows[k])[:, 1]) <= 2 * np.array(rows[k])[:, 2])
                        for k in keys])
        print(f"{h} ms, model's own band: {100 * raw.min():.1f} to {100 * raw.max():.1f} %, "
              f"{((raw >= .9) & (raw <= .98)).sum()} of {len(raw)} in 90-98 %")
        for tau in (10.0, 20.0, 40.0):
            for floor in (0.25, 0.5, 1.0):
                c = np.array([coverage(*np.array(rows[k]).T, h / 1e3, tau, floor, 25.0, 3.0)
                              for k in keys])
                print(f"  memory {tau:4.0f} s, scale >= {floor:.2f}: {100 * c.min():.1f} to "
                      f"{100 * c.max():.1f} %, {((c >= .9) & (c <= .98)).sum()} of {len(c)} in 90-98 %")


if __name__ == "__main__":
    main()
