"""Least-squares fits used by the §2 experiments."""
import numpy as np


def linear_fit(x, y):
    """Least-squares y = a + b x.  Returns (b, a, r2)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.size < 2 or x.size != y.size:
        raise ValueError("need at least two (x, y) pairs of equal length")
    A = np.vstack([np.ones_like(x), x]).T
    (a, b), *_ = np.linalg.lstsq(A, y, rcond=None)
    res = y - (a + b * x)
    sst = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res ** 2)) / sst if sst > 0 else 1.0
    return float(b), float(a), r2


def loglog_slope(x, y):
    """Slope of log y against log x (least squares), with R^2: (slope, log_prefactor, r2)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if np.any(x <= 0) or np.any(y <= 0):
        raise ValueError("log-log fit needs positive data")
    return linear_fit(np.log(x), np.log(y))


def exp_fit(eps, dj):
    """Fit log|dJ| = log C - c/eps by least squares.  Returns dict(c, C, r2)."""
    eps = np.asarray(eps, dtype=float)
    dj = np.abs(np.asarray(dj, dtype=float))
    if np.any(dj <= 0):
        raise ValueError("exp fit needs nonzero |dJ|")
    b, a, r2 = linear_fit(1.0 / eps, np.log(dj))
    return {"c": -b, "C": float(np.exp(a)), "log_C": a, "r2": r2}


def decades(y):
    """log10(max|y| / min|y|)."""
    y = np.abs(np.asarray(y, dtype=float))
    return float(np.log10(y.max() / y.min()))
