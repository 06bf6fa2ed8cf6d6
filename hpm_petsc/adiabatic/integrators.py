"""Compiled time integrators for q'' = f(q, t) (see problems.py).

Names (``METHODS``):

* ``verlet``   – Störmer–Verlet, drift–kick–drift (order 2, symplectic)
* ``yoshida4`` – Yoshida/Forest–Ruth triple-jump composition of Verlet (order 4, symplectic)
* ``yoshida6`` – Yoshida 6th-order composition, solution A, 7 Verlet stages (order 6, symplectic)
* ``rk4``      – classical Runge–Kutta (order 4, not symplectic)
* ``gbs``      – Gragg–Bulirsch–Stoer extrapolation of the modified midpoint rule
                 (even sequence 2, 4, 6, ...; k columns give order 2k), adaptive step
                 control on the embedded lower-order tableau entry; the high-accuracy
                 reference (rtol ~ 1e-13).  With ``adaptive=False`` it takes fixed steps.

Time dependence is handled in the extended phase space: the splitting is
A = |p|^2/2 + p_t (drift: q and t advance) and B = U(q, t) (kick evaluated at the
current time of the drift), so every composition keeps its order for
non-autonomous problems.  Times inside a step are computed as t0 + h*(n + c_k)
from the step counter (no accumulated round-off in t); the state update of the
symplectic methods and of rk4 uses Kahan compensated summation.

All kernels are ``@njit(cache=True)``; arrays are only indexed inside their
allocated ranges (record buffers are filled only while ``irec < nrec``).
"""
import math
import time as _time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .problems import NDIAG, NDOF, NPAR, diagnostics, force

SPLITTING = ("verlet", "yoshida4", "yoshida6")
METHODS = ("verlet", "yoshida4", "yoshida6", "rk4", "gbs")
ORDER = {"verlet": 2, "yoshida4": 4, "yoshida6": 6, "rk4": 4}   # gbs: 2 * columns
STAGES = {"verlet": 1, "yoshida4": 3, "yoshida6": 7, "rk4": 4}   # force evaluations / step


def composition_weights(name):
    if name == "verlet":
        return np.array([1.0])
    if name == "yoshida4":
        c = 2.0 ** (1.0 / 3.0)
        w1 = 1.0 / (2.0 - c)
        return np.array([w1, -c * w1, w1])
    if name == "yoshida6":
        # H. Yoshida, Phys. Lett. A 150 (1990) 262, solution A
        w1 = -1.17767998417887
        w2 = 0.235573213359357
        w3 = 0.784513610477560
        w0 = 1.0 - 2.0 * (w1 + w2 + w3)
        return np.array([w3, w2, w1, w0, w1, w2, w3])
    raise ValueError(f"not a splitting method: {name}")


def splitting_coefficients(name):
    """Drift coefficients a (s+1), kick coefficients b (s), kick times c (s) of a
    symmetric composition of drift-kick-drift Verlet steps (adjacent drifts merged)."""
    w = composition_weights(name)
    s = w.size
    a = np.empty(s + 1)
    a[0] = 0.5 * w[0]
    for k in range(1, s):
        a[k] = 0.5 * (w[k - 1] + w[k])
    a[s] = 0.5 * w[s - 1]
    b = w.copy()
    c = np.cumsum(a[:s])
    return a, b, c


@njit(cache=True)
def _record(rec, irec, t, d):
    if irec < rec.shape[0]:
        rec[irec, 0] = t
        for k in range(NDIAG):
            rec[irec, 1 + k] = d[k]
        return irec + 1
    return irec


@njit(cache=True)
def _track(d, d0, dmax):
    for k in range(NDIAG):
        e = abs(d[k] - d0[k])
        if e > dmax[k]:
            dmax[k] = e


@njit(cache=True)
def run_split(prob, par, q0, p0, t0, h, nsteps, a, b, c, compensated, stride, rec):
    n = q0.size
    s = b.size
    q = q0.copy()
    p = p0.copy()
    cq = np.zeros(n)
    cp = np.zeros(n)
    f = np.zeros(n)
    d0 = np.zeros(NDIAG)
    d = np.zeros(NDIAG)
    dmax = np.zeros(NDIAG)
    diagnostics(prob, q, p, t0, par, d0)
    irec = _record(rec, 0, t0, d0)
    for step in range(nsteps):
        tn = t0 + step * h
        for k in range(s + 1):
            ha = a[k] * h
            for i in range(n):
                if compensated:
                    y = ha * p[i] - cq[i]
                    tmp = q[i] + y
                    cq[i] = (tmp - q[i]) - y
                    q[i] = tmp
                else:
                    q[i] += ha * p[i]
            if k < s:
                force(prob, q, tn + c[k] * h, par, f)
                hb = b[k] * h
                for i in range(n):
                    if compensated:
                        y = hb * f[i] - cp[i]
                        tmp = p[i] + y
                        cp[i] = (tmp - p[i]) - y
                        p[i] = tmp
                    else:
                        p[i] += hb * f[i]
        t = t0 + (step + 1) * h
        diagnostics(prob, q, p, t, par, d)
        _track(d, d0, dmax)
        if stride > 0 and (step + 1) % stride == 0:
            irec = _record(rec, irec, t, d)
    info = np.array([nsteps, 0, nsteps * s], dtype=np.int64)
    return q, p, d0, d, dmax, irec, info


@njit(cache=True)
def _rhs(prob, par, t, z, n, dz):
    for i in range(n):
        dz[i] = z[n + i]
    force(prob, z[:n], t, par, dz[n:])


@njit(cache=True)
def run_rk4(prob, par, q0, p0, t0, h, nsteps, compensated, stride, rec):
    n = q0.size
    m = 2 * n
    z = np.empty(m)
    z[:n] = q0
    z[n:] = p0
    cz = np.zeros(m)
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    zt = np.empty(m)
    d0 = np.zeros(NDIAG)
    d = np.zeros(NDIAG)
    dmax = np.zeros(NDIAG)
    diagnostics(prob, z[:n], z[n:], t0, par, d0)
    irec = _record(rec, 0, t0, d0)
    for step in range(nsteps):
        t = t0 + step * h
        _rhs(prob, par, t, z, n, k1)
        for i in range(m):
            zt[i] = z[i] + 0.5 * h * k1[i]
        _rhs(prob, par, t + 0.5 * h, zt, n, k2)
        for i in range(m):
            zt[i] = z[i] + 0.5 * h * k2[i]
        _rhs(prob, par, t + 0.5 * h, zt, n, k3)
        for i in range(m):
            zt[i] = z[i] + h * k3[i]
        _rhs(prob, par, t + h, zt, n, k4)
        for i in range(m):
            inc = h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if compensated:
                y = inc - cz[i]
                tmp = z[i] + y
                cz[i] = (tmp - z[i]) - y
                z[i] = tmp
            else:
                z[i] += inc
        tn = t0 + (step + 1) * h
        diagnostics(prob, z[:n], z[n:], tn, par, d)
        _track(d, d0, dmax)
        if stride > 0 and (step + 1) % stride == 0:
            irec = _record(rec, irec, tn, d)
    info = np.array([nsteps, 0, 4 * nsteps], dtype=np.int64)
    return z[:n].copy(), z[n:].copy(), d0, d, dmax, irec, info


@njit(cache=True)
def run_gbs(prob, par, q0, p0, t0, t1, h0, ncol, adaptive, rtol, atol, hmax, max_steps, stride, rec):
    """Gragg–Bulirsch–Stoer with sequence n_j = 2 (j+1), j < ncol; order 2*ncol.

    adaptive=False: fixed steps of size h0 (h0 must divide t1 - t0 into an integer
    number of steps; the last step is clipped to end exactly at t1).
    hmax > 0 caps the adaptive step (diagnostics are sampled at accepted steps only).
    """
    n = q0.size
    m = 2 * n
    z = np.empty(m)
    z[:n] = q0
    z[n:] = p0
    tab = np.zeros((ncol, ncol, m))
    f0 = np.empty(m)
    fm = np.empty(m)
    u0 = np.empty(m)
    u1 = np.empty(m)
    u2 = np.empty(m)
    d0 = np.zeros(NDIAG)
    d = np.zeros(NDIAG)
    dmax = np.zeros(NDIAG)
    diagnostics(prob, z[:n], z[n:], t0, par, d0)
    irec = _record(rec, 0, t0, d0)
    t = t0
    H = h0
    span = t1 - t0
    nacc = 0
    nrej = 0
    nfev = 0
    expo = 1.0 / (2.0 * ncol - 1.0)
    while (t1 - t) > 1e-14 * (abs(t1) + abs(span)) and nacc + nrej < max_steps:
        last = False
        if adaptive and hmax > 0 and H > hmax:
            H = hmax
        if t + H >= t1 or (not adaptive and t + 1.5 * H > t1):
            H = t1 - t
            last = True
        _rhs(prob, par, t, z, n, f0)
        nfev += 1
        for j in range(ncol):
            nj = 2 * (j + 1)
            hs = H / nj
            for i in range(m):
                u0[i] = z[i]
                u1[i] = z[i] + hs * f0[i]
            for s in range(1, nj):
                _rhs(prob, par, t + s * hs, u1, n, fm)
                nfev += 1
                for i in range(m):
                    u2[i] = u0[i] + 2.0 * hs * fm[i]
                    u0[i] = u1[i]
                    u1[i] = u2[i]
            for i in range(m):
                tab[j, 0, i] = u1[i]
            for k in range(1, j + 1):
                r = (nj / (2.0 * (j - k + 1))) ** 2 - 1.0
                for i in range(m):
                    tab[j, k, i] = tab[j, k - 1, i] + (tab[j, k - 1, i] - tab[j - 1, k - 1, i]) / r
        K = ncol - 1
        err = 0.0
        for i in range(m):
            zn = tab[K, K, i]
            sc = atol + rtol * max(abs(z[i]), abs(zn))
            e = (zn - tab[K, K - 1, i]) / sc
            err += e * e
        err = math.sqrt(err / m)
        if not math.isfinite(err):
            nrej = -1          # flag: non-finite solution (blow-up)
            break
        if (not adaptive) or err <= 1.0:
            for i in range(m):
                z[i] = tab[K, K, i]
            if last:
                t = t1
            else:
                t = t + H
            nacc += 1
            diagnostics(prob, z[:n], z[n:], t, par, d)
            _track(d, d0, dmax)
            if stride > 0 and nacc % stride == 0:
                irec = _record(rec, irec, t, d)
            if adaptive:
                fac = 0.94 * (0.65 / max(err, 1e-300)) ** expo
                H = H * min(4.0, max(0.25, fac))
        else:
            nrej += 1
            fac = 0.94 * (0.65 / err) ** expo
            H = H * min(0.9, max(0.2, fac))
            if last:
                last = False
    info = np.array([nacc, nrej, nfev], dtype=np.int64)
    return z[:n].copy(), z[n:].copy(), d0, d, dmax, irec, info


@dataclass
class Result:
    """Outcome of one integration."""
    method: str
    q: np.ndarray           # final positions
    p: np.ndarray           # final momenta
    d0: np.ndarray          # diagnostics at t0 (see problems.DIAG_NAMES)
    d1: np.ndarray          # diagnostics at t1
    dmax: np.ndarray        # max_t |d(t) - d(t0)| over all (accepted) steps
    record: np.ndarray      # (nrec, 1 + NDIAG): t, diagnostics every `stride` steps
    nsteps: int
    nrejected: int
    nfev: int
    h: float                # fixed step (or initial step for adaptive gbs)
    wall: float = 0.0
    extra: dict = field(default_factory=dict)


def integrate(prob, par, q0, p0, t0, t1, method="yoshida6", nsteps=None, h=None,
              rtol=1e-12, atol=1e-14, columns=8, adaptive=True, compensated=True,
              nrec=0, max_steps=10_000_000, hmax=None):
    """Integrate problem `prob` from t0 to t1 and return a :class:`Result`.

    Fixed-step methods need `nsteps` (or `h`, rounded up to an integer number of steps).
    `nrec` > 0 records about `nrec` samples of the diagnostics, equally spaced in steps
    (for adaptive gbs: the first `nrec` accepted steps).  `hmax` caps the gbs step, so
    max-over-time diagnostics (sampled at accepted steps) resolve the fast oscillation.
    """
    if method not in METHODS:
        raise ValueError(f"unknown integrator {method!r}; choose from {METHODS}")
    q0 = np.ascontiguousarray(q0, dtype=np.float64)
    p0 = np.ascontiguousarray(p0, dtype=np.float64)
    par = np.ascontiguousarray(par, dtype=np.float64)
    if prob not in NDOF:
        raise ValueError(f"unknown problem code {prob!r}")
    if q0.size != NDOF[prob] or p0.size != NDOF[prob]:
        raise ValueError("initial data has the wrong size for this problem")
    if par.size < NPAR[prob]:
        raise ValueError("parameter vector too short for this problem")
    span = float(t1) - float(t0)
    if not span > 0:
        raise ValueError("need t1 > t0")
    if method != "gbs" or not adaptive:
        if nsteps is None:
            if h is None or not h > 0:
                raise ValueError("give nsteps or h > 0")
            nsteps = int(math.ceil(span / h - 1e-9))
        nsteps = max(int(nsteps), 1)
        h = span / nsteps
    if method == "gbs" and adaptive and h is None:
        h = span / 1000.0
    est = nsteps if nsteps is not None else 0
    stride = max(1, -(-est // nrec)) if (nrec > 0 and est > 0) else (1 if nrec > 0 else 0)
    rec = np.zeros((nrec + 1 if nrec > 0 else 1, 1 + NDIAG))
    tic = _time.perf_counter()
    if method in SPLITTING:
        a, b, c = splitting_coefficients(method)
        out = run_split(prob, par, q0, p0, float(t0), h, nsteps, a, b, c, compensated, stride, rec)
    elif method == "rk4":
        out = run_rk4(prob, par, q0, p0, float(t0), h, nsteps, compensated, stride, rec)
    else:
        if columns < 2:
            raise ValueError("gbs needs at least 2 columns")
        out = run_gbs(prob, par, q0, p0, float(t0), float(t1), float(h), int(columns),
                      bool(adaptive), float(rtol), float(atol),
                      float(hmax) if hmax else 0.0, int(max_steps), stride, rec)
    wall = _time.perf_counter() - tic
    q, p, d0, d1, dmax, irec, info = out
    if method == "gbs" and info[1] < 0:
        raise FloatingPointError("gbs: non-finite solution")
    if method == "gbs" and info[0] + info[1] >= max_steps:
        raise RuntimeError("gbs: maximum number of steps exceeded")
    return Result(method, q, p, d0, d1, dmax, rec[:irec] if nrec > 0 else rec[:0],
                  int(info[0]), int(info[1]), int(info[2]), float(h), wall)
