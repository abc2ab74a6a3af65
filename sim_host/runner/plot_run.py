#!/usr/bin/env python3
"""Plots of a needle-insertion run: reads OUT/run.csv (and OUT/reactive/run.csv if present),
writes PNGs into OUT. Uses only Debian's python3-matplotlib and python3-numpy.

usage: plot_run.py OUT_DIR
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(row for row in f if not row.startswith("#")))
    if not rows:
        raise SystemExit(f"plot_run: {path} has no rows")
    cols = {}
    for key in rows[0]:
        try:
            cols[key] = np.array([float(r[key]) for r in rows])
        except ValueError:
            cols[key] = np.array([r[key] for r in rows])
    return cols


def insertion_mask(run):
    return run["in_insertion"] > 0.5


def plot_tip_tracking(run, out):
    fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    t = run["t_s"]
    for ax, axis in zip(axes, "xyz"):
        ax.plot(t, run[f"truth_{axis}_mm"], color="0.6", lw=2.5, label="true target (path + motion)")
        ax.plot(t, run[f"ref_{axis}_mm"], color="tab:orange", lw=1.2, label="GP reference")
        ax.plot(t, run[f"tip_{axis}_mm"], color="tab:blue", lw=0.8, ls="--", label="needle tip")
        ax.set_ylabel(f"{axis} [mm]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title("Needle tip vs reference vs true target (robot base frame)")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "tip_tracking.png"), dpi=110)
    plt.close(fig)


def plot_tip_error(run, reactive, out):
    fig, axes = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    t = run["t_s"]
    axes[0].plot(t, run["err_truth_mm"], lw=0.8, label="tip vs true target (predictive)")
    axes[0].plot(t, run["err_ref_mm"], lw=0.8, label="tip vs GP reference")
    if reactive is not None:
        axes[0].plot(reactive["t_s"], reactive["err_truth_mm"], lw=0.8, alpha=0.7,
                     label="tip vs true target (reactive baseline)")
    axes[0].axhline(1.0, color="r", ls=":", label="1 mm requirement")
    axes[0].set_ylabel("position error [mm]")
    axes[0].set_yscale("log")
    axes[0].legend(fontsize=8)
    axes[1].plot(t, run["err_truth_deg"], lw=0.8, label="vs true target")
    axes[1].plot(t, run["err_ref_deg"], lw=0.8, label="vs GP reference")
    axes[1].axhline(0.1, color="r", ls=":", label="0.1 deg requirement")
    axes[1].set_ylabel("orientation error [deg]")
    axes[1].set_yscale("log")
    axes[1].set_xlabel("time [s]")
    axes[1].legend(fontsize=8)
    ins = insertion_mask(run)
    if ins.any():
        for ax in axes:
            ax.axvspan(t[ins][0], t[ins][-1], color="g", alpha=0.05)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "tip_error.png"), dpi=110)
    plt.close(fig)


def plot_gp(run, out):
    fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    t = run["t_s"]
    for ax, axis in zip(axes, "xyz"):
        mean = run[f"gp150_{axis}_mm"]
        std = run[f"gp150_band_sd_{axis}_mm"]
        ax.fill_between(t, mean - 2 * std, mean + 2 * std, color="tab:orange", alpha=0.3,
                        label="GP 150 ms ahead, +-2 sd band (calibrated)")
        ax.plot(t, mean, color="tab:orange", lw=1.0, label="GP mean, predicted 150 ms earlier")
        ax.plot(t, run[f"motion_truth_{axis}_mm"], color="k", lw=0.8, label="true target motion")
        meas = run[f"meas_{axis}_mm"]
        ok = np.isfinite(meas)
        ax.plot(t[ok], meas[ok], ".", ms=1.5, color="tab:blue", label="tracker samples")
        ax.set_ylabel(f"{axis} [mm]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title("Target motion: measurements, GP prediction 150 ms ahead with confidence band")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "gp_prediction.png"), dpi=110)
    plt.close(fig)


def plot_joints(run, limits, out):
    fig, axes = plt.subplots(7, 1, figsize=(11, 12), sharex=True)
    t = run["t_s"]
    for j, ax in enumerate(axes):
        q = np.degrees(run[f"q{j + 1}_rad"])
        ax.plot(t, q, lw=1.0, label=f"A{j + 1}")
        ax.plot(t, np.degrees(run[f"qr{j + 1}_rad"]), lw=0.8, ls="--", label="reference")
        lim = limits[j]
        ax.axhline(lim, color="r", ls=":")
        ax.axhline(-lim, color="r", ls=":")
        pad = max(5.0, 0.2 * (q.max() - q.min()))
        ax.set_ylim(max(-lim - 5, q.min() - pad), min(lim + 5, q.max() + pad))
        ax.set_ylabel(f"A{j + 1} [deg]")
        ax.grid(alpha=0.3)
    axes[0].set_title("Joint trajectories (limits dotted where in view)")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "joints.png"), dpi=110)
    plt.close(fig)


def plot_cycle_times(run, out):
    fig, ax = plt.subplots(figsize=(8, 4))
    us = run["compute_us"]
    ax.hist(us, bins=80, color="tab:blue")
    ax.axvline(np.median(us), color="k", ls="--", label=f"median {np.median(us):.0f} us")
    ax.axvline(np.percentile(us, 99), color="tab:orange", ls="--",
               label=f"p99 {np.percentile(us, 99):.0f} us")
    ax.set_xlabel("controller step() compute time [us] (Ts = 5000 us)")
    ax.set_ylabel("cycles")
    ax.set_yscale("log")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, "cycle_time_histogram.png"), dpi=110)
    plt.close(fig)


def main():
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    out = sys.argv[1]
    run = load(os.path.join(out, "run.csv"))
    reactive_path = os.path.join(out, "reactive", "run.csv")
    reactive = load(reactive_path) if os.path.exists(reactive_path) else None
    summary = json.load(open(os.path.join(out, "summary.json")))
    limits_deg = summary["joint_position_limits_deg"]  # written by run_recorder.cpp from joint_limits.hpp
    plot_tip_tracking(run, out)
    plot_tip_error(run, reactive, out)
    plot_gp(run, out)
    plot_joints(run, limits_deg, out)
    plot_cycle_times(run, out)
    print(f"plot_run: wrote tip_tracking, tip_error, gp_prediction, joints, cycle_time_histogram PNGs to {out}")


if __name__ == "__main__":
    main()
