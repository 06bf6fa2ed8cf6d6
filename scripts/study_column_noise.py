"""The resting column's round-off noise on fine grids, and what the smoothing does to it (a
study, not a test — docs/column.md "Round-off noise"; issue 8's E_os/ω floor on 1024 cells).

For the resting column (cases/hydrostatic_column.yaml, no probe, no heating) on 256, 512 and
1024 cells at Δt = 0.0025, 0.00125, 0.000625 (the acoustic limit of each), without smoothing and
with α = 2Δz (smoothing.solver fft), over t = 2:

    residual0    max |A_k| of the massive particles at t = 0 (the balance: one rounding)
    first_move   the first step at which any X_k differs from its start, and the time
    jump         max |A_k| one step later
    median       median over t = 1 … 2 of max |A_k| (recorded every 0.05)
    ke           the kinetic energy at t = 2
    stiffness    the smallest and largest ω² of the linearised unsmoothed column: the force's
                 Jacobian by central differences, symmetrised in the mass metric
    ulp_times_stiffness   ulp(2) × that ω²: the acceleration one rounding of one X_k gives

    python scripts/study_column_noise.py          (≈ 20 s; writes output/study_column_noise.json)
"""
import json
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
import petsc4py  # noqa: E402

petsc4py.init([sys.argv[0]])
from petsc4py import PETSc  # noqa: E402

from hpm_petsc.config.loader import load_case  # noqa: E402
from hpm_petsc.run import Run  # noqa: E402

CASE = ROOT / "cases" / "hydrostatic_column.yaml"
DT = {256: 0.0025, 512: 0.00125, 1024: 0.000625}
T_END = 2.0
RECORD = 0.05
HEIGHT = 3.0  # the grid's [0.25, 3.25]


def make_run(cells, dt, alpha):
    opts = {"grid_cells": f"[{cells}]", "time_dt": str(dt), "output_progress": "false"}
    if alpha:
        opts.update(smoothing_alpha=repr(alpha), smoothing_solver="fft")
    return Run(load_case(str(CASE), opts), PETSc.COMM_SELF)


def max_acc(run):
    with run.particles.fields("A", "mass") as (A, m):
        return float(np.abs(A[m > 0, 0]).max())


def noise(cells, alpha):
    dt = DT[cells]
    run = make_run(cells, dt, alpha)
    try:
        st = run.stepper
        st.start()
        with run.particles.fields("X", "mass") as (X, m):
            X0, mass = X[:, 0].copy(), m.copy()
        res0 = max_acc(run)
        every = int(round(RECORD / dt))
        first = jump = None
        rec = []
        for n in range(int(round(T_END / dt))):
            st.step(n, n * dt)
            if first is None:
                with run.particles.fields("X") as X:
                    moved = bool(np.any(X[:, 0] != X0))
                if moved:
                    first = n + 1
            elif jump is None:
                jump = max_acc(run)
            if (n + 1) % every == 0:
                rec.append(((n + 1) * dt, max_acc(run)))
        t, a = np.array(rec).T
        with run.particles.fields("V") as V:
            ke = float(0.5 * np.sum(mass * V[:, 0] ** 2))
        return dict(cells=cells, dt=dt, alpha=alpha, residual0=res0, first_move=first,
                    first_move_t=None if first is None else first * dt, jump=jump,
                    median=float(np.median(a[t >= 1.0 - 1e-9])), ke=ke)
    finally:
        run.destroy()


def stiffness(cells, h_cells=1e-6):
    """Largest ω² of the linearised unsmoothed column (dense FD Jacobian, interaction range of
    the cubic deposit and gather: 4 cells; colours 12 cells apart)."""
    run = make_run(cells, DT[cells], 0.0)
    try:
        def acc():
            run.model.accelerations()
            with run.particles.fields("A") as A:
                return A[:, 0].copy()
        with run.particles.fields("X", "mass") as (X, m):
            X0, mass = X[:, 0].copy(), m.copy()
        order = np.argsort(X0)
        dz = HEIGHT / cells
        h = h_cells * dz
        n = len(X0)
        J = np.zeros((n, n))
        stride = 48
        for c in range(stride):
            idx = order[c::stride]
            d = []
            for sgn in (1.0, -1.0):
                with run.particles.fields("X") as X:
                    X[:, 0] = X0
                    X[idx, 0] += sgn * h
                d.append(acc())
            col = (d[0] - d[1]) / (2 * h)
            for k in idx:
                near = np.abs(X0 - X0[k]) < 6 * dz
                J[near, k] = col[near]
        s = np.sqrt(mass)
        K = -(s[:, None] * J / s[None, :])
        w = np.linalg.eigvalsh(0.5 * (K + K.T))
        return float(w[0]), float(w[-1])
    finally:
        run.destroy()


def main():
    t0 = time.perf_counter()
    rows = [noise(c, a) for c in sorted(DT) for a in (0.0, 2.0 * HEIGHT / c)]
    stiff = {c: stiffness(c) for c in sorted(DT)}
    ulp2 = float(np.spacing(2.0))
    print(f"{'cells':>5s} {'α':>8s} {'Δt':>9s} {'res(0)':>8s} {'1st move':>9s} {'jump':>8s} "
          f"{'median t=1…2':>12s} {'KE(2)':>8s}")
    for r in rows:
        mv = f"{r['first_move']} ({r['first_move_t']:.3f})" if r["first_move"] else "none"
        jp = f"{r['jump']:.1e}" if r["jump"] is not None else "-"
        print(f"{r['cells']:5d} {r['alpha']:8.5f} {r['dt']:9.6f} {r['residual0']:8.1e} "
              f"{mv:>9s} {jp:>8s} {r['median']:12.1e} {r['ke']:8.1e}")
    for c, (lo, hi) in stiff.items():
        print(f"{c} cells, no smoothing: ω² from {lo:.3f} to {hi:.3e}; ω_max·Δt = "
              f"{np.sqrt(hi) * DT[c]:.2f}; ulp(2) × ω²_max = {ulp2 * hi:.1e}")
    out = ROOT / "output" / "study_column_noise.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(dict(case=str(CASE.relative_to(ROOT)), rows=rows,
                                   stiffness={str(c): dict(min=lo, max=hi, ulp_times_max=ulp2 * hi)
                                              for c, (lo, hi) in stiff.items()},
                                   wall_time_s=time.perf_counter() - t0), indent=1))
    print(f"wrote {out.relative_to(ROOT)} ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
