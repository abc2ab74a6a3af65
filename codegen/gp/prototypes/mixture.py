#!/usr/bin/python3
"""Mixture of the controller's GP and the AR baselines, weighted by recent errors (causal), from
   gp_eval --trace-dir tests/data/real_traces --horizon-ms 150 --horizon-ms 300 --band-csv band.csv:
   mixture.py band.csv"""
import csv, sys, collections
import numpy as np
rows = collections.defaultdict(list)
with open(sys.argv[1]) as f:
    r = csv.reader(f); head = next(r)
    for x in r:
        rows[(x[0], float(x[1]))].append(x)
ci = {n: i for i, n in enumerate(head)}
def mix(t, E, H, tau, mode):
    """E: (n, m) errors of m predictors at times t; weights from errors known before t_i."""
    n, m = E.shape
    out = np.empty(n)
    for i in range(n):
        known = t + H <= t[i]
        if known.sum() < 20:
            out[i] = E[i].mean(); continue
        w8 = np.exp((t[known] - t[i]) / tau)
        Ek = E[known]
        if mode == "inv":
            mse = (w8[:, None] * Ek**2).sum(0)
            w = 1 / mse; w /= w.sum()
        else:  # constrained LS stacking, sum w = 1, two-stage via ridge
            A = (Ek * w8[:, None]).T @ Ek + 1e-9 * np.eye(m)
            ones = np.ones(m)
            x = np.linalg.solve(A, ones); w = x / x.sum()
            w = np.clip(w, 0, None); w /= w.sum()
        out[i] = E[i] @ w
    return out
res = collections.defaultdict(dict)
for (trace, H), xs in sorted(rows.items()):
    axes = sorted(set(x[ci["axis"]] for x in xs))
    sums = collections.defaultdict(float); cnt = 0
    for ax in axes:
        sel = [x for x in xs if x[ci["axis"]] == ax]
        t = np.array([float(x[ci["t_s"]]) for x in sel])
        g = np.array([float(x[ci["error"]]) for x in sel])
        ar = np.array([float(x[ci["error_ar"]]) for x in sel])
        axz = np.array([float(x[ci["error_ar_xyz"]]) for x in sel])
        kf = np.array([float(x[ci["error_kalman"]]) for x in sel])
        cands = {"gp": g, "ar": ar, "ar_xyz": axz,
                 "mix_inv(gp,ar_xyz)": mix(t, np.stack([g, axz], 1), H / 1000, 20.0, "inv"),
                 "stack(gp,ar_xyz)": mix(t, np.stack([g, axz], 1), H / 1000, 20.0, "ls"),
                 "stack(gp,ar,ar_xyz)": mix(t, np.stack([g, ar, axz], 1), H / 1000, 20.0, "ls"),
                 "stack(ar,ar_xyz)": mix(t, np.stack([ar, axz], 1), H / 1000, 20.0, "ls")}
        for k, v in cands.items(): sums[k] += (v**2).sum()
        cnt = len(sel)
    for k, v in sums.items(): res[H].setdefault(k, []).append(np.sqrt(v / cnt))
for H, d in res.items():
    best = np.minimum(np.array(d["ar"]), np.array(d["ar_xyz"]))
    print(f"{H:.0f} ms: " + "  ".join(f"{k} mean {np.mean(v):.4f} (ratio {np.mean(v)/np.mean(best):.3f}, worst file {np.max(np.array(v)/best):.3f})" for k, v in d.items()))
