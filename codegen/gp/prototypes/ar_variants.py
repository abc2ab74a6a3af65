#!/usr/bin/python3
"""Linear variants of the least-squares autoregression on the real traces (causal; tuning on
t in [20, 60) s; scored from 60 s):  ar_variants.py tests/data/real_traces"""
import glob, sys
import numpy as np
from prototype_common import load, lags, rolling, ar_pred, err3, FIT_S

files = sorted(glob.glob(sys.argv[1] + "/*.csv"))
res = {}
for f in files:
    t, Y = load(f)
    row = {}
    for H in (0.15, 0.30):
        T = np.stack([np.interp(t + H, t, Y[:, a]) for a in range(3)], 1)
        okt = t + H <= t[-1]
        score = (t >= FIT_S) & okt
        sel = (t >= 20) & (t + H <= FIT_S)
        def choose(make, grid):
            best = None
            for g in grid:
                P = make(g)
                e = err3(P, T, sel)
                if not np.isfinite(e): continue
                if best is None or e < best[0]: best = (e, g, P)
            return best[2], best[1]
        C = {}
        C["ar"], kar = choose(lambda K: ar_pred(t, Y, H, K), (5, 10, 15, 20))
        C["ar_xyz"], _ = choose(lambda K: ar_pred(t, Y, H, K, cross=True), (5, 10, 15, 20))
        C["ar_forget"], _ = choose(lambda g: ar_pred(t, Y, H, g[0], win_s=120, forget_s=g[1]),
                                   [(K, f_) for K in (10, 20) for f_ in (10.0, 20.0, 40.0)])
        C["ar_long"], _ = choose(lambda K: ar_pred(t, Y, H, K), (30, 40))
        # piecewise-linear: lag features times [1, sign of velocity]
        def pw(X, own):
            s = np.sign(-own[:, :1])   # y(t) - y(t - dt) > 0 : inhale
            return np.hstack([X, X * s, s])
        C["ar_pw"], _ = choose(lambda K: ar_pred(t, Y, H, K, extra=pw), (5, 10, 15))
        # ensemble of AR orders and windows
        Ps = [ar_pred(t, Y, H, K, win_s=w) for K in (5, 10, 15, 20) for w in (30.0, 60.0)]
        C["ar_ens"] = np.nanmean(np.stack(Ps), 0)
        base = min(err3(C[k], T, score) for k in ("ar", "ar_xyz"))
        row[H] = {k: np.sqrt(err3(v, T, score)) for k, v in C.items()}
    res[f] = row
    print(f.split("/")[-1][:16], " ".join(f"{H}:" + ",".join(f"{k}={v:.3f}" for k, v in row[H].items()) for H in row), flush=True)
for H in (0.15, 0.30):
    names = res[files[0]][H].keys()
    m = {k: np.mean([res[f][H][k] for f in files]) for k in names}
    best_base = np.array([min(res[f][H]["ar"], res[f][H]["ar_xyz"]) for f in files])
    print(H, " ".join(f"{k}={v:.4f}" for k, v in m.items()))
    print(H, "worst ratio vs min(ar,ar_xyz):", " ".join(f"{k}={np.max([res[f][H][k] for f in files] / best_base):.3f}" for k in names))
