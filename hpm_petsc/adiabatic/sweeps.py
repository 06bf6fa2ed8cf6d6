"""Sweeps over eps for the three §2 model problems (pure functions, no MPI).

Every sweep integrates each eps independently, so a sweep may be split over MPI
ranks (see run.py) without changing any number.  Error estimates: a fixed-step
method is run with N and 2N steps and the reported value is the 2N run; the
estimate is |value(N) - value(2N)| (for an order-p method this over-estimates the
error of the 2N run by a factor ~2^p - 1).  For the adaptive ``gbs`` the second
run uses rtol/atol multiplied by 10 (coarser) and the same rule applies.
"""
import math

import numpy as np

from . import problems as P
from .integrators import integrate

GBS_SAMPLES_PER_PERIOD = 32


def eps_grid(eps_min, eps_max, count, spacing="linear"):
    if count == 1:
        return np.array([float(eps_min)])
    if spacing == "linear":
        return np.linspace(eps_min, eps_max, count)
    if spacing == "log":
        return np.geomspace(eps_min, eps_max, count)
    if spacing == "inverse":   # uniform in 1/eps
        return np.sort(1.0 / np.linspace(1.0 / eps_max, 1.0 / eps_min, count))
    raise ValueError(f"unknown spacing {spacing!r}")


def _pair(prob, par, q0, p0, t0, t1, method, nsteps, rtol, atol, columns, nrec=0, hmax=None):
    """(fine, coarse) results used for the value and its error estimate."""
    if method == "gbs":
        fine = integrate(prob, par, q0, p0, t0, t1, "gbs", rtol=rtol, atol=atol,
                         columns=columns, nrec=nrec, hmax=hmax)
        coarse = integrate(prob, par, q0, p0, t0, t1, "gbs", rtol=10 * rtol, atol=10 * atol,
                           columns=columns, hmax=hmax)
    else:
        fine = integrate(prob, par, q0, p0, t0, t1, method, nsteps=2 * nsteps, nrec=nrec)
        coarse = integrate(prob, par, q0, p0, t0, t1, method, nsteps=nsteps)
    return fine, coarse


def steps_for(eps, omega_max, t0, t1, steps_per_period, dt=None):
    """Number of steps: `steps_per_period` per fast period 2 pi eps / omega_max,
    or a fixed `dt` when given."""
    if dt is not None:
        return max(1, int(math.ceil((t1 - t0) / dt - 1e-9)))
    period = 2.0 * math.pi * eps / omega_max
    return max(1, int(math.ceil((t1 - t0) / period * steps_per_period)))


# ---------------------------------------------------------------------------
# §2.1 varying oscillator
# ---------------------------------------------------------------------------

def vo_omega_max(t0, t1, omega="sin", a=0.5, b=1.0, n=20001):
    w = P.vo_omega(np.linspace(t0, t1, n), omega, a, b)
    return float(w.max()), float(w.min())


def varying_oscillator_sweep(eps_values, omega="sin", a=0.5, b=1.0, t0=0.0, t1=1.0,
                             y0=0.0, v0=1.0, method="yoshida6", steps_per_period=64,
                             dt=None, rtol=1e-12, atol=1e-14, columns=8):
    """max_t |J(t) - J(t0)| / J(t0) for each eps (plus its error estimate)."""
    wmax, wmin = vo_omega_max(t0, t1, omega, a, b)
    if wmin <= 0:
        raise ValueError("omega(t) must stay positive on [t0, t1]")
    rows = {k: [] for k in ("eps", "j0", "max_rel_dj", "err_max_rel_dj", "rel_dj_end", "nsteps")}
    for eps in eps_values:
        par = P.vo_params(eps, omega, a, b)
        q0 = np.array([y0])
        p0 = np.array([v0])
        n = steps_for(eps, wmax, t0, t1, steps_per_period, dt)
        # gbs: at most GBS_SAMPLES_PER_PERIOD accepted steps per fast period for the max over t
        hmax = 2.0 * math.pi * eps / wmax / GBS_SAMPLES_PER_PERIOD
        fine, coarse = _pair(P.VARYING_OSCILLATOR, par, q0, p0, t0, t1, method, n, rtol, atol,
                             columns, hmax=hmax)
        j0 = fine.d0[0]
        rows["eps"].append(float(eps))
        rows["j0"].append(float(j0))
        rows["max_rel_dj"].append(float(fine.dmax[0] / j0))
        rows["err_max_rel_dj"].append(float(abs(fine.dmax[0] - coarse.dmax[0]) / j0))
        rows["rel_dj_end"].append(float((fine.d1[0] - j0) / j0))
        rows["nsteps"].append(int(fine.nsteps))
    return {k: np.asarray(v) for k, v in rows.items()}


def verlet_step_table(eps_values, omega="sin", a=0.5, b=1.0, t0=0.0, t1=1.0, y0=0.0, v0=1.0,
                      dt_eps=0.2, dt_eps2=2.0, ref_steps_per_period=64):
    """Störmer–Verlet with dt = dt_eps * eps  (O(eps)) versus dt = dt_eps2 * eps^2
    (O(eps^2)), compared with the converged max_t |J(t)-J(0)|/J(0) (yoshida6)."""
    wmax, _ = vo_omega_max(t0, t1, omega, a, b)
    out = {k: [] for k in ("eps", "ref", "sv_dt_eps", "sv_dt_eps2", "dt_eps", "dt_eps2",
                           "sv_dt_eps_end", "sv_dt_eps2_end", "ref_end")}
    for eps in eps_values:
        par = P.vo_params(eps, omega, a, b)
        q0 = np.array([y0])
        p0 = np.array([v0])
        ref = integrate(P.VARYING_OSCILLATOR, par, q0, p0, t0, t1, "yoshida6",
                        nsteps=steps_for(eps, wmax, t0, t1, ref_steps_per_period))
        r1 = integrate(P.VARYING_OSCILLATOR, par, q0, p0, t0, t1, "verlet", h=dt_eps * eps)
        r2 = integrate(P.VARYING_OSCILLATOR, par, q0, p0, t0, t1, "verlet", h=dt_eps2 * eps * eps)
        j0 = ref.d0[0]
        out["eps"].append(float(eps))
        out["ref"].append(float(ref.dmax[0] / j0))
        out["sv_dt_eps"].append(float(r1.dmax[0] / j0))
        out["sv_dt_eps2"].append(float(r2.dmax[0] / j0))
        out["dt_eps"].append(float(r1.h))
        out["dt_eps2"].append(float(r2.h))
        out["ref_end"].append(float(abs(ref.d1[0] - j0) / j0))
        out["sv_dt_eps_end"].append(float(abs(r1.d1[0] - j0) / j0))
        out["sv_dt_eps2_end"].append(float(abs(r2.d1[0] - j0) / j0))
    return {k: np.asarray(v) for k, v in out.items()}


# ---------------------------------------------------------------------------
# §2.2 slow-fast system
# ---------------------------------------------------------------------------

def sf_omega_max(x0, v0, j0, k="quadratic", k_a=1.0, v_k=1.0, v_q=0.0, margin=0.5, n=200001):
    """max sqrt(K(x)) over the x-interval the reduced motion can reach
    (connected component of {E_red-potential <= E_red(0) + margin} containing x0)."""
    x = np.linspace(x0 - 20.0, x0 + 20.0, n)
    kk = P.k_numpy(x, k, k_a)
    pot = 0.5 * v_k * x * x + 0.25 * v_q * x ** 4 + 0.5 * j0 * np.sqrt(kk)
    k0 = float(P.k_numpy(x0, k, k_a))
    e0 = 0.5 * v0 * v0 + 0.5 * v_k * x0 * x0 + 0.25 * v_q * x0 ** 4 + 0.5 * j0 * math.sqrt(k0)
    ok = pot <= e0 + margin
    i0 = int(np.argmin(np.abs(x - x0)))
    lo = i0
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    hi = i0
    while hi < n - 1 and ok[hi + 1]:
        hi += 1
    return float(np.sqrt(kk[lo:hi + 1].max()))


def slow_fast_sweep(eps_values, k="quadratic", k_a=1.0, v_k=1.0, v_q=0.0, v_g=0.0,
                    x0=1.0, v0=0.0, j0=1.0, phase=0.0, t0=0.0, t1=1.0, method="yoshida6",
                    steps_per_period=64, dt=None, rtol=1e-12, atol=1e-14, columns=8):
    """Distance to the Rubin–Ungar solution and variation of E_red, J, E for each eps."""
    wmax = sf_omega_max(x0, v0, j0, k, k_a, v_k, v_q)
    keys = ("eps", "max_dist", "err_max_dist", "max_dered", "err_max_dered", "max_dj",
            "err_max_dj", "max_de", "nsteps")
    rows = {kk: [] for kk in keys}
    for eps in eps_values:
        par = P.sf_params(eps, k, k_a, v_k, v_q, v_g, j0)
        q0, p0 = P.sf_initial(x0, v0, j0, k, k_a, eps, phase)
        n = steps_for(eps, wmax, t0, t1, steps_per_period, dt)
        hmax = 2.0 * math.pi * eps / wmax / GBS_SAMPLES_PER_PERIOD
        fine, coarse = _pair(P.SLOW_FAST, par, q0, p0, t0, t1, method, n, rtol, atol, columns,
                             hmax=hmax)
        rows["eps"].append(float(eps))
        rows["max_dist"].append(float(fine.dmax[2]))
        rows["err_max_dist"].append(float(abs(fine.dmax[2] - coarse.dmax[2])))
        rows["max_dered"].append(float(fine.dmax[1]))
        rows["err_max_dered"].append(float(abs(fine.dmax[1] - coarse.dmax[1])))
        rows["max_dj"].append(float(fine.dmax[0]))
        rows["err_max_dj"].append(float(abs(fine.dmax[0] - coarse.dmax[0])))
        rows["max_de"].append(float(fine.dmax[3]))
        rows["nsteps"].append(int(fine.nsteps))
    return {kk: np.asarray(v) for kk, v in rows.items()}


def slow_fast_series(eps, k="quadratic", k_a=1.0, v_k=1.0, v_q=0.0, v_g=0.0, x0=1.0, v0=0.0,
                     j0=1.0, phase=0.0, t0=0.0, t1=1.0, method="yoshida6", steps_per_period=64, dt=None,
                     nrec=2000):
    wmax = sf_omega_max(x0, v0, j0, k, k_a, v_k, v_q)
    q0, p0 = P.sf_initial(x0, v0, j0, k, k_a, eps, phase)
    par = P.sf_params(eps, k, k_a, v_k, v_q, v_g, j0)
    n = steps_for(eps, wmax, t0, t1, steps_per_period, dt)
    return integrate(P.SLOW_FAST, par, q0, p0, t0, t1, method, nsteps=n, nrec=nrec)


# ---------------------------------------------------------------------------
# §2.5 two oscillators
# ---------------------------------------------------------------------------

def two_oscillators_run(eps, t0=-10.0, t1=10.0, method="yoshida6", steps_per_period=200,
                        dt=None, rtol=1e-13, atol=1e-15, columns=8, nrec=0):
    """One eps: returns dict with dE, dJ, dJ1, dJ2 (t1 minus t0) and their error estimates."""
    par = P.to_params(eps)
    q0, p0 = P.to_initial()
    n = steps_for(eps, P.TWO_OSC_OMEGA_MAX, t0, t1, steps_per_period, dt)
    fine, coarse = _pair(P.TWO_OSCILLATORS, par, q0, p0, t0, t1, method, n, rtol, atol,
                         columns, nrec=nrec)
    df = fine.d1 - fine.d0
    dc = coarse.d1 - coarse.d0
    out = {"eps": float(eps), "dE": float(df[0]), "dJ": float(df[1]), "dJ1": float(df[2]),
           "dJ2": float(df[3]), "err_dE": float(abs(df[0] - dc[0])),
           "err_dJ": float(abs(df[1] - dc[1])), "err_dJ1": float(abs(df[2] - dc[2])),
           "J0": float(fine.d0[1]), "nsteps": int(fine.nsteps), "nfev": int(fine.nfev),
           "wall": float(fine.wall + coarse.wall)}
    return out, fine


def two_oscillators_sweep(eps_values, **kw):
    rows = [two_oscillators_run(e, **kw)[0] for e in eps_values]
    return {k: np.asarray([r[k] for r in rows]) for k in rows[0]}
