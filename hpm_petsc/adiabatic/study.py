"""Work-precision study for the §2.5 two-oscillator problem: wall time versus the
error in dJ = J(t1) - J(t0) for every integrator over a range of step sizes
(tolerances for gbs)."""
import time

import numpy as np

from . import problems as P
from .integrators import integrate
from .sweeps import steps_for

DEFAULT_SETTINGS = {
    "verlet": [50, 100, 200, 400, 800, 1600, 3200, 6400, 12800, 25600],
    "yoshida4": [25, 50, 100, 200, 400, 800, 1600, 3200],
    "yoshida6": [25, 50, 100, 200, 400, 800],
    "rk4": [25, 50, 100, 200, 400, 800, 1600, 3200],
    "gbs": [1e-6, 1e-8, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14],
}


def reference_dj(eps, t0=-10.0, t1=10.0, steps_per_period=1600):
    """dJ from yoshida6 with `steps_per_period` and twice that; returns (value, error bound)."""
    par = P.to_params(eps)
    q0, p0 = P.to_initial()
    n = steps_for(eps, P.TWO_OSC_OMEGA_MAX, t0, t1, steps_per_period)
    a = integrate(P.TWO_OSCILLATORS, par, q0, p0, t0, t1, "yoshida6", nsteps=n)
    b = integrate(P.TWO_OSCILLATORS, par, q0, p0, t0, t1, "yoshida6", nsteps=2 * n)
    da = a.d1[1] - a.d0[1]
    db = b.d1[1] - b.d0[1]
    return float(db), float(abs(da - db))


def _timed(fn, min_time=0.05, max_rep=20):
    best = np.inf
    total = 0.0
    out = None
    for _ in range(max_rep):
        tic = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - tic
        best = min(best, dt)
        total += dt
        if total >= min_time:
            break
    return out, best


def work_precision(eps_values=(0.04, 0.07, 0.1), settings=None, t0=-10.0, t1=10.0):
    settings = DEFAULT_SETTINGS if settings is None else settings
    rows = []
    par_q = P.to_initial()
    for eps in eps_values:
        ref, ref_err = reference_dj(eps, t0, t1)
        par = P.to_params(eps)
        q0, p0 = par_q
        for method, values in settings.items():
            for v in values:
                if method == "gbs":
                    fn = lambda: integrate(P.TWO_OSCILLATORS, par, q0, p0, t0, t1, "gbs",
                                           rtol=v, atol=v * 1e-2)
                else:
                    n = steps_for(eps, P.TWO_OSC_OMEGA_MAX, t0, t1, v)
                    fn = lambda: integrate(P.TWO_OSCILLATORS, par, q0, p0, t0, t1, method, nsteps=n)
                fn()   # warm-up (JIT)
                res, wall = _timed(fn)
                dj = float(res.d1[1] - res.d0[1])
                rows.append({"eps": float(eps), "method": method,
                             "setting": float(v), "setting_kind": "rtol" if method == "gbs" else "steps_per_period",
                             "nsteps": res.nsteps, "nfev": res.nfev, "wall": float(wall),
                             "dJ": dj, "err": float(abs(dj - ref)), "ref_dJ": ref, "ref_err": ref_err})
    return rows


def cheapest(rows, eps, target):
    """For each method, the cheapest row at `eps` whose error is below `target` (or None)."""
    out = {}
    for r in rows:
        if r["eps"] != eps or r["err"] > target:
            continue
        m = r["method"]
        if m not in out or r["wall"] < out[m]["wall"]:
            out[m] = r
    return out
