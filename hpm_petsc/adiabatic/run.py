"""Case runner for the §2 model problems (called by the CLI).

``run(case, outdir, comm)``: the eps sweep is split round-robin over the ranks of
`comm` and gathered with ``allgather`` (every rank makes the same collective calls);
each eps is integrated independently, so all numbers are identical for any number of
ranks.  Rank 0 writes results.h5, sweep.csv and the PNGs into `outdir`; every rank
returns the same summary dict.
"""
import csv
import pathlib
import time

import numpy as np

from . import fits
from . import problems as P
from . import sweeps
from .integrators import integrate
from .schema import SlowFastCase, TwoOscillatorsCase, VaryingOscillatorCase


def _split_map(comm, items, fn):
    """[fn(x) for x in items], computed round-robin over ranks, returned on every rank."""
    rank = 0 if comm is None else comm.Get_rank()
    size = 1 if comm is None else comm.Get_size()
    mine = [(i, fn(items[i])) for i in range(rank, len(items), size)]
    parts = [mine] if comm is None else comm.allgather(mine)
    out = [None] * len(items)
    for part in parts:
        for i, v in part:
            out[i] = v
    return out


def _stack(rows):
    return {k: np.asarray([r[k] for r in rows]) for k in rows[0]}


def _write_csv(path, table, keys):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for i in range(len(table[keys[0]])):
            w.writerow([repr(float(table[k][i])) if np.issubdtype(np.asarray(table[k]).dtype, np.floating)
                        else int(table[k][i]) for k in keys])


def _write_h5(path, groups, attrs):
    import h5py
    with h5py.File(path, "w") as f:
        for k, v in attrs.items():
            f.attrs[k] = v
        for gname, tab in groups.items():
            g = f.create_group(gname)
            for k, v in tab.items():
                g.create_dataset(k, data=np.asarray(v))


def _rank(comm):
    return 0 if comm is None else comm.Get_rank()


def _finish(comm):
    if comm is not None:
        comm.Barrier()


def _max_over_ranks(comm, x):
    """Rank-local timings differ; report the max so every rank returns the same dict."""
    return float(x) if comm is None else float(comm.allreduce(float(x), op=_mpi_max()))


def _mpi_max():
    from mpi4py import MPI
    return MPI.MAX


def _fl(x):
    return [float(v) for v in np.asarray(x).ravel()]


def run(case, outdir: pathlib.Path, comm) -> dict:
    outdir = pathlib.Path(outdir)
    if _rank(comm) == 0:
        outdir.mkdir(parents=True, exist_ok=True)
    if isinstance(case, TwoOscillatorsCase):
        return _run_two_oscillators(case, outdir, comm)
    if isinstance(case, VaryingOscillatorCase):
        return _run_varying_oscillator(case, outdir, comm)
    if isinstance(case, SlowFastCase):
        return _run_slow_fast(case, outdir, comm)
    raise TypeError(f"not an adiabatic case: {type(case).__name__}")


# ---------------------------------------------------------------------------

def _run_two_oscillators(case, outdir, comm):
    eps = list(case.physics.values())
    it = case.integrator
    tm = case.time
    kw = dict(t0=tm.t0, t1=tm.t1, method=it.name, steps_per_period=tm.steps_per_period,
              dt=tm.dt, rtol=it.rtol, atol=it.atol, columns=it.columns)
    tic = time.perf_counter()
    rows = _split_map(comm, eps, lambda e: sweeps.two_oscillators_run(e, **kw)[0])
    sweep_wall = _max_over_ranks(comm, time.perf_counter() - tic)
    sw = _stack(rows)
    absdj = np.abs(sw["dJ"])
    summary = {"problem": "two_oscillators", "integrator": it.name,
               "steps_per_period": tm.steps_per_period, "eps_count": len(eps),
               "eps_min": float(min(eps)), "eps_max": float(max(eps)),
               "J0": float(sw["J0"][0]),
               "decades_dJ": fits.decades(absdj) if np.all(absdj > 0) else float("nan"),
               "max_err_ratio_dJ": float(np.max(sw["err_dJ"] / absdj)) if np.all(absdj > 0) else float("inf"),
               "sweep_wall_s": float(sweep_wall),
               "eps": _fl(sw["eps"]), "dJ": _fl(sw["dJ"]), "err_dJ": _fl(sw["err_dJ"]),
               "dJ1": _fl(sw["dJ1"]), "dE": _fl(sw["dE"])}
    fit = None
    if len(eps) >= 3 and np.all(absdj > 0):
        fit = fits.exp_fit(sw["eps"], sw["dJ"])
        summary.update({"fit_c": fit["c"], "fit_C": fit["C"], "fit_r2": fit["r2"]})
    small = sw["eps"] <= 0.07 + 1e-12
    if np.any(small) and np.all(absdj[small] > 0):
        summary["min_ratio_dJ1_over_dJ_eps_le_0.07"] = float(np.min(np.abs(sw["dJ1"][small]) / absdj[small]))
    if _rank(comm) == 0:
        series = {}
        for e in sorted({min(eps), max(eps)}):
            _, fine = sweeps.two_oscillators_run(e, nrec=4000, **kw)
            series[f"eps={e:g}"] = fine.record
        keys = ["eps", "dE", "dJ", "dJ1", "dJ2", "err_dE", "err_dJ", "err_dJ1", "J0", "nsteps", "nfev"]
        _write_csv(outdir / "sweep.csv", sw, keys)
        groups = {"sweep": {k: sw[k] for k in keys}}
        for lab, rec in series.items():
            groups[f"series/{lab}"] = {"t": rec[:, 0], "E": rec[:, 1], "J": rec[:, 2],
                                       "J1": rec[:, 3], "J2": rec[:, 4]}
        attrs = {"problem": "two_oscillators", "integrator": it.name}
        if fit:
            attrs.update({"fit_c": fit["c"], "fit_C": fit["C"], "fit_r2": fit["r2"]})
        _write_h5(outdir / "results.h5", groups, attrs)
        if case.output.plot:
            from .plots import plot_two_oscillators
            plot_two_oscillators(sw, fit, outdir / "two_oscillators.png", series)
    _finish(comm)
    return summary


def _run_varying_oscillator(case, outdir, comm):
    ph = case.physics
    tm = case.time
    it = case.integrator
    eps = list(ph.values())
    kw = dict(omega=ph.omega, a=ph.omega_a, b=ph.omega_b, t0=tm.t0, t1=tm.t1, y0=ph.y0, v0=ph.v0)
    tic = time.perf_counter()
    rows = _split_map(comm, eps, lambda e: {k: v[0] for k, v in sweeps.varying_oscillator_sweep(
        [e], method=it.name, steps_per_period=tm.steps_per_period, dt=tm.dt, rtol=it.rtol,
        atol=it.atol, columns=it.columns, **kw).items()})
    sw = _stack(rows)
    summary = {"problem": "varying_oscillator", "integrator": it.name, "eps_count": len(eps),
               "eps_min": float(min(eps)), "eps_max": float(max(eps)),
               "eps": _fl(sw["eps"]), "max_rel_dJ": _fl(sw["max_rel_dj"]),
               "max_err_ratio": float(np.max(sw["err_max_rel_dj"] / sw["max_rel_dj"]))}
    slope = None
    if len(eps) >= 2:
        s, a, r2 = fits.loglog_slope(sw["eps"], sw["max_rel_dj"])
        slope = {"slope": s, "r2": r2}
        summary.update({"slope": s, "slope_r2": r2})
    table = None
    if case.verlet.enabled:
        vl = case.verlet
        trows = _split_map(comm, list(vl.eps_list), lambda e: {k: v[0] for k, v in sweeps.verlet_step_table(
            [e], dt_eps=vl.dt_eps, dt_eps2=vl.dt_eps2, ref_steps_per_period=tm.steps_per_period,
            **kw).items()})
        table = _stack(trows)
        summary["verlet_table"] = {k: _fl(v) for k, v in table.items()}
        if len(vl.eps_list) >= 2:
            for col in ("ref", "sv_dt_eps", "sv_dt_eps2"):
                summary[f"verlet_slope_{col}"] = fits.loglog_slope(table["eps"], table[col])[0]
    summary["sweep_wall_s"] = _max_over_ranks(comm, time.perf_counter() - tic)
    if _rank(comm) == 0:
        keys = ["eps", "j0", "max_rel_dj", "err_max_rel_dj", "rel_dj_end", "nsteps"]
        _write_csv(outdir / "sweep.csv", sw, keys)
        groups = {"sweep": {k: sw[k] for k in keys}}
        if table is not None:
            groups["verlet_table"] = table
            _write_csv(outdir / "verlet_table.csv", table, list(table.keys()))
        # one time series (largest eps) of J(t)
        e = max(eps)
        par = P.vo_params(e, ph.omega, ph.omega_a, ph.omega_b)
        wmax, _ = sweeps.vo_omega_max(tm.t0, tm.t1, ph.omega, ph.omega_a, ph.omega_b)
        n = sweeps.steps_for(e, wmax, tm.t0, tm.t1, tm.steps_per_period, tm.dt)
        r = integrate(P.VARYING_OSCILLATOR, par, np.array([ph.y0]), np.array([ph.v0]), tm.t0, tm.t1,
                      it.name, nsteps=n, rtol=it.rtol, atol=it.atol, columns=it.columns, nrec=4000)
        groups[f"series/eps={e:g}"] = {"t": r.record[:, 0], "J": r.record[:, 1], "y": r.record[:, 3]}
        _write_h5(outdir / "results.h5", groups, {"problem": "varying_oscillator", "integrator": it.name})
        if case.output.plot:
            from .plots import plot_varying_oscillator
            plot_varying_oscillator(sw, slope or {"slope": float("nan")}, table,
                                    outdir / "varying_oscillator.png")
    _finish(comm)
    return summary


def _run_slow_fast(case, outdir, comm):
    ph = case.physics
    tm = case.time
    it = case.integrator
    eps = list(ph.values())
    kw = dict(k=ph.k, k_a=ph.k_a, v_k=ph.v_k, v_q=ph.v_q, v_g=ph.v_g, x0=ph.x0, v0=ph.v0,
              j0=ph.j0, phase=ph.phase, t0=tm.t0, t1=tm.t1, method=it.name,
              steps_per_period=tm.steps_per_period, dt=tm.dt)
    tic = time.perf_counter()
    rows = _split_map(comm, eps, lambda e: {k: v[0] for k, v in sweeps.slow_fast_sweep(
        [e], rtol=it.rtol, atol=it.atol, columns=it.columns, **kw).items()})
    sweep_wall = _max_over_ranks(comm, time.perf_counter() - tic)
    sw = _stack(rows)
    summary = {"problem": "slow_fast", "integrator": it.name, "eps_count": len(eps),
               "eps_min": float(min(eps)), "eps_max": float(max(eps)),
               "sweep_wall_s": sweep_wall,
               "eps": _fl(sw["eps"]), "max_dist": _fl(sw["max_dist"]),
               "max_dEred": _fl(sw["max_dered"]), "max_dJ": _fl(sw["max_dj"]),
               "max_dE": _fl(sw["max_de"])}
    slopes = {"dist": float("nan"), "dered": float("nan"), "dj": float("nan")}
    if len(eps) >= 2:
        for key, col in (("dist", "max_dist"), ("dered", "max_dered"), ("dj", "max_dj")):
            if np.all(sw[col] > 0):
                slopes[key] = fits.loglog_slope(sw["eps"], sw[col])[0]
        summary.update({"slope_dist": slopes["dist"], "slope_dEred": slopes["dered"],
                        "slope_dJ": slopes["dj"]})
    if _rank(comm) == 0:
        keys = ["eps", "max_dist", "err_max_dist", "max_dered", "err_max_dered", "max_dj",
                "err_max_dj", "max_de", "nsteps"]
        _write_csv(outdir / "sweep.csv", sw, keys)
        groups = {"sweep": {k: sw[k] for k in keys}}
        series = {}
        skw = {k: v for k, v in kw.items()}
        for e in sorted({min(eps), max(eps)}):
            r = sweeps.slow_fast_series(e, nrec=4000, **skw)
            series[f"eps={e:g}"] = r.record
            groups[f"series/eps={e:g}"] = {"t": r.record[:, 0], "J": r.record[:, 1],
                                          "E_red": r.record[:, 2], "x_minus_xred": r.record[:, 3],
                                          "E": r.record[:, 4]}
        _write_h5(outdir / "results.h5", groups, {"problem": "slow_fast", "integrator": it.name})
        if case.output.plot:
            from .plots import plot_slow_fast
            plot_slow_fast(sw, slopes, series, outdir / "slow_fast.png")
    _finish(comm)
    return summary
