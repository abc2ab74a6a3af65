#!/usr/bin/python3
"""Shared pieces of the NumPy prototypes (firmware/gp/README.md): trace loading, lag features,
rolling least squares (refit at every sample on the last window of samples whose target is known).
Debian's python3-numpy: run with /usr/bin/python3."""
import numpy as np

DT = 0.1      # lag step, s
FIT_S = 60.0  # fit interval; scoring starts here


def load(path):
    d = np.loadtxt(path, delimiter=",", comments="#", skiprows=2)
    return d[:, 0] - d[0, 0], d[:, 1:4]

def lags(t, y, K):
    return np.stack([np.interp(t - (k + 1) * DT, t, y) - y for k in range(K)], 1)

def rolling(Xa, z, ok, t, H, win_s, forget_s=None, ridge=1e-6):
    n, d = Xa.shape
    w = ok.astype(float)
    zz = np.where(ok, z, 0.0)
    if forget_s is None:
        wt = w
    else:
        wt = w * np.exp((t - t[-1]) / forget_s)   # weights exp(t_j / tau), rescaled per query
    outer = np.einsum("ni,nj->nij", Xa * wt[:, None], Xa)
    S = np.concatenate([np.zeros((1, d, d)), np.cumsum(outer, 0)])
    b = np.concatenate([np.zeros((1, d)), np.cumsum(Xa * (wt * zz)[:, None], 0)])
    hi = np.searchsorted(t + H, t, side="right")
    lo = np.searchsorted(t, t - win_s, side="left")
    A = S[hi] - S[lo]; r = b[hi] - b[lo]
    cnt = hi - lo
    tr = np.trace(A, axis1=1, axis2=2)
    A = A + (ridge * tr / d + 1e-300)[:, None, None] * np.eye(d)
    good = cnt >= 3 * d
    pred = np.full(n, np.nan)
    coef = np.linalg.solve(A[good], r[good][..., None])[..., 0]
    pred[good] = (Xa[good] * coef).sum(1)
    return pred

def ar_pred(t, Y, H, K, win_s=60.0, forget_s=None, cross=False, extra=None):
    n = len(t)
    feats = [lags(t, Y[:, a], K) for a in range(3)]
    P = np.empty_like(Y)
    for a in range(3):
        X = np.hstack(feats) if cross else feats[a]
        if extra is not None: X = extra(X, feats[a])
        Xa = np.hstack([X, np.ones((n, 1))])
        z = np.interp(t + H, t, Y[:, a]) - Y[:, a]
        ok = t + H <= t[-1]
        P[:, a] = Y[:, a] + rolling(Xa, z, ok, t, H, win_s, forget_s)
    return P

def err3(P, T, idx):
    e = P[idx] - T[idx]
    return (e**2).sum(1).mean()

