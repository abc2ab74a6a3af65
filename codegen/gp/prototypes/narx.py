#!/usr/bin/python3
"""GP-NARX prototype: z = y(t+H) - y(t) ~ GP(lag vector), RBF + linear kernel, sliding window.
   narx.py tests/data/real_traces [first step]   (every step-th file from first)"""
import glob, sys
import numpy as np
from prototype_common import load, lags, ar_pred, err3, DT, FIT_S

def narx(t, Y, H, K, win_s, lam, ell_scale, refit_every=5, cross=False):
    n = len(t)
    P = np.full_like(Y, np.nan)
    feats = [lags(t, Y[:, a], K) for a in range(3)]
    hi = np.searchsorted(t + H, t, side="right")
    for a in range(3):
        X = np.hstack(feats) if cross else feats[a]
        z = np.interp(t + H, t, Y[:, a]) - Y[:, a]
        # length scale: median lag-vector norm on the first 20 s (causal)
        i20 = np.searchsorted(t, 20.0)
        ell = ell_scale * np.median(np.linalg.norm(X[K:i20], axis=1))
        alpha = None
        for m in range(n):
            if m % refit_every == 0 or alpha is None:
                lo = np.searchsorted(t, t[m] - win_s)
                rows = np.arange(lo, hi[m])
                if len(rows) < 50:
                    continue
                Xw = X[rows]; zw = z[rows]
                zm = zw.mean()
                d2 = ((Xw[:, None, :] - Xw[None, :, :])**2).sum(-1)
                s2 = zw.var()
                Kmat = s2 * np.exp(-0.5 * d2 / ell**2) + s2 * (Xw @ Xw.T) / (ell**2)
                L = np.linalg.cholesky(Kmat + lam * s2 * np.eye(len(rows)))
                alpha = np.linalg.solve(L.T, np.linalg.solve(L, zw - zm))
                Xref, s2ref, zmref = Xw, s2, zm
            x = X[m]
            k = s2ref * np.exp(-0.5 * ((Xref - x)**2).sum(1) / ell**2) + s2ref * (Xref @ x) / ell**2
            P[m, a] = Y[m, a] + zmref + k @ alpha
    return P

files = sorted(glob.glob(sys.argv[1] + "/*.csv"))
files = files[int(sys.argv[2])::int(sys.argv[3])] if len(sys.argv) > 3 else files
for f in files:
    t, Y = load(f)
    out = []
    for H in (0.15, 0.30):
        T = np.stack([np.interp(t + H, t, Y[:, a]) for a in range(3)], 1)
        okt = t + H <= t[-1]
        score = (t >= FIT_S) & okt
        sel = (t >= 30) & (t + H <= FIT_S)
        best = None
        for K in (10,):
            for lam in (0.1,):
                for es in (1.0, 3.0):
                    P = narx(t, Y, H, K, 40.0, lam, es)
                    e = err3(P, T, sel)
                    if best is None or e < best[0]: best = (e, (K, lam, es), P)
        ar = min((err3(ar_pred(t, Y, H, K), T, sel), K) for K in (5, 10, 15, 20))
        Par = ar_pred(t, Y, H, ar[1])
        out.append(f"H={H} narx={np.sqrt(err3(best[2], T, score)):.4f} {best[1]} ar={np.sqrt(err3(Par, T, score)):.4f}")
    print(f.split("/")[-1][:16], " | ".join(out), flush=True)
