#!/usr/bin/python3
"""Reliability plot of the predictor's band from `gp_eval --band-csv FILE`.

Left: observed coverage of +-z sd (noise included) against the nominal Gaussian coverage, per
axis, all traces pooled (on the diagonal = honest band; below = overconfident). Right: observed
RMS error against the predicted sd, in bins of predicted sd (on the diagonal = honest spread).

    plot_band_reliability.py BAND.csv OUT.png [--horizon-ms 150]
"""
import argparse
import csv
import math
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("band_csv")
    parser.add_argument("out_png")
    parser.add_argument("--horizon-ms", type=float, default=150.0)
    args = parser.parse_args()

    errors, sds = defaultdict(list), defaultdict(list)
    with open(args.band_csv, newline="") as f:
        for row in csv.DictReader(f):
            if abs(float(row["horizon_ms"]) - args.horizon_ms) > 1e-9:
                continue
            errors[row["axis"]].append(float(row["error"]))
            sds[row["axis"]].append(float(row["sd"]))
    if not errors:
        raise SystemExit(f"{args.band_csv}: no rows at {args.horizon_ms} ms")

    fig, (ax_cov, ax_sd) = plt.subplots(1, 2, figsize=(11, 4.8))
    z = np.linspace(0.0, 3.0, 61)
    nominal = np.array([math.erf(v / math.sqrt(2.0)) for v in z])
    ax_cov.plot(nominal, nominal, "k--", lw=1, label="honest")
    for axis in sorted(errors):
        e = np.abs(np.array(errors[axis]))
        s = np.array(sds[axis])
        observed = [(e <= v * s).mean() for v in z]
        inside2 = (e <= 2.0 * s).mean()
        ax_cov.plot(nominal, observed, label=f"{axis} (+-2 sd: {100 * inside2:.1f} %)")
        edges = np.quantile(s, np.linspace(0.0, 1.0, 11))
        centres, rms = [], []
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = (s >= lo) & (s <= hi)
            if m.sum() >= 20:
                centres.append(s[m].mean())
                rms.append(math.sqrt((np.array(errors[axis])[m] ** 2).mean()))
        ax_sd.plot(centres, rms, "o-", label=axis)
    ax_cov.axvline(math.erf(2.0 / math.sqrt(2.0)), color="grey", lw=0.8)
    ax_cov.set_xlabel("nominal coverage of +-z sd")
    ax_cov.set_ylabel("observed coverage")
    ax_cov.set_title(f"band coverage, {args.horizon_ms:.0f} ms ahead")
    ax_cov.legend(fontsize=8)
    top = max(max(ax_sd.get_xlim()), max(ax_sd.get_ylim()))
    ax_sd.plot([0, top], [0, top], "k--", lw=1)
    ax_sd.set_xlabel("predicted sd (mm)")
    ax_sd.set_ylabel("observed RMS error (mm)")
    ax_sd.set_title("error vs predicted sd (deciles of sd)")
    ax_sd.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out_png, dpi=110)


if __name__ == "__main__":
    main()
