"""The HPM force is the exact gradient of the modified energy (physics/hpm.py): at random particle
positions, next to the bottom wall and across the periodic boundary, in d = 1, 2, 3,

    m_k A_k = −∂E/∂X_k,   E(X) = g Σ m_k k·X_k + Σ_i γ_i [e(µ̃_i) + ρ0T0 c_i µ_i],   µ̃ = Aµ

(kinetic energy does not depend on X), checked by central differences to 1e-6 relative to
|m_k A_k|.  This holds only because the balance correction enters E with the unsmoothed µ and
the force with c, and the force uses Aπ (the consistent smoothing): a force without either
misses by ≥ 1e-3 relative (test_the_check_sees_a_wrong_force).

Round-off.  E(X ± h e) − E(X) is ~1e-13 of E for a step of h = 1e-5 cell, below the round-off
of model.energies() (~10⁴ terms), so the difference is taken term by term (Energy.change): the
deposit is linear in each particle's charge, so δµ comes from particle k alone; δµ̃ = A δµ is
smoothed as a field of its own; e(µ̃ + δµ̃) − e(µ̃) is evaluated without cancellation.
test_energy_change_is_model_energies checks this against model.energies() at a step large
enough for those to resolve it.  The smoothing solves run at rtol 1e-14: at the default 1e-10
the solver error (weighted by e' = ρ0T0π ≈ 10 where the force feels only the variation of π)
is ~4e-7 of the force.  Measured worst over 8 seeds at h = 1e-5 cell: 4e-9 (1D), 6e-8 (2D),
2e-8 (3D); rounding grows as 1/h below (6e-7 at 1e-6 cell), truncation as h² above (2e-7 in 1D
at 1e-4 cell).

Serial runs on COMM_SELF (each rank does the same under mpiexec: cheap)."""
import math

import numpy as np
import pytest
from conftest import PETSc, load, petsc_options

from hpm_petsc.run import Run

H = 1e-5  # the difference step, in cells
CASES = {
    "1D column": ("hydrostatic_column.yaml", {}),
    "2D slice, smoothing": ("conveyor_belt_small.yaml", dict(heating_Q0=0, smoothing_rtol=1e-14)),
    "3D, smoothing": ("rotating_conveyor_belt_small.yaml", dict(heating_Q0=0, rotation_f0=0,
                                                                 smoothing_rtol=1e-14)),
    "2D slice, fft smoothing": ("conveyor_belt_small.yaml", dict(heating_Q0=0,
                                                                 smoothing_solver="fft")),
    "3D, fft smoothing": ("rotating_conveyor_belt_small.yaml", dict(heating_Q0=0, rotation_f0=0,
                                                                    smoothing_solver="fft")),
}


class Energy:
    """E(X) − E(X0) when particle k moves, for the run's model at positions X0."""

    def __init__(self, run):
        self.model, self.grid = run.model, run.grid
        m, g = self.model, self.grid
        m.deposit_density()
        self.mut0 = g.owned(m.mu).copy()
        self.gamma = g.owned(g.gamma).copy()
        self.c = g.owned(m.correction).copy() if m.correction is not None else 0.0
        t = m.thermo
        self.p = t.kappa + 1.0
        self.coef = t.rho0T0 * t.cp / self.p   # e(µ) = coef µ^p
        self.rho0T0 = t.rho0T0
        with run.particles.fields("X", "mass", "theta") as (X, mass, theta):
            self.X0, self.mass = X.copy(), mass.copy()
            self.q = mass * theta / t.rho0T0
        self.local, self.work = g.da.createLocalVec(), g.global_vec()
        self.src, self.dst = g.global_vec(), g.global_vec()

    def _e_change(self, d):
        """Σ γ_i [e(µ̃0_i + d_i) − e(µ̃0_i)] with no cancellation against e(µ̃0)."""
        b = self.mut0
        terms = np.zeros_like(b)
        pos = b > 0
        rel = d[pos] / b[pos]
        terms[pos] = self.coef * b[pos] ** self.p * np.expm1(self.p * np.log1p(rel))
        terms[~pos] = self.coef * np.maximum(b[~pos] + d[~pos], 0.0) ** self.p
        return math.fsum((self.gamma * terms).ravel())

    def _deposit_one(self, k, X):
        """µ of particle k alone at X: Σ_i q_k ψ_i(X)/γ_i (ghosts summed like the model's)."""
        g = self.grid
        self.local.set(0.0)
        bad = self.model.kernels.deposit(np.array([X], float), self.q[k:k + 1],
                                         *g.kernel_args(), self.local.getArray())
        assert bad < 0
        g.add_local_to_global(self.local, self.work)
        return g.owned(self.work) / self.gamma

    def change(self, k, X):
        """E − E0 with particle k at X (every other particle where it was).  The deposit is
        linear in each particle's charge, so δµ = µ_k(X) − µ_k(X0) from particle k alone."""
        m, g = self.model, self.grid
        x0 = self.X0[k]
        dmu = self._deposit_one(k, X) - self._deposit_one(k, x0)
        if m.smoother is not None:
            g.owned(self.src)[...] = dmu
            self.dst.set(0.0)
            m.smoother.apply(self.src, self.dst)
            dmut = g.owned(self.dst).copy()
        else:
            dmut = dmu
        return (m.g * self.mass[k] * (X[-1] - x0[-1]) + self._e_change(dmut)
                + self.rho0T0 * math.fsum((self.gamma * self.c * dmu).ravel()))

    def destroy(self):
        for v in (self.local, self.work, self.src, self.dst):
            v.destroy()


def wrap(x, grid):
    lo, hi = np.asarray(grid.lower, float), np.asarray(grid.upper, float)
    per = np.asarray(grid.periodic, bool)
    return np.where(per, lo + np.mod(x - lo, hi - lo), x)


def setup(name, seed=1):
    """A run on COMM_SELF with every particle moved at random by ≤ ¼ cell (forces of order
    m g), and the particles to check: three random ones, one next to the bottom wall and, in
    2D/3D, one whose spline support wraps the periodic boundary and one that a step of h
    carries across it."""
    case_file, kw = CASES[name]
    run = Run(load(case_file, output_progress="false", **kw), PETSc.COMM_SELF)
    g = run.grid
    lo, hi = np.asarray(g.lower, float), np.asarray(g.upper, float)
    cell = (hi - lo) / np.asarray(g.cells)
    rng = np.random.default_rng(seed)
    with run.particles.fields("X", "mass") as (X, m):
        X += rng.uniform(-0.25, 0.25, X.shape) * cell
        X[:] = np.clip(wrap(X, g), lo + 1e-3 * cell, hi - 1e-3 * cell)
        pick = [int(k) for k in rng.choice(np.flatnonzero(m > 0), 6, replace=False)]
        X[pick[3], -1] = lo[-1] + 0.3 * cell[-1]                      # bottom wall
        if g.dim > 1:
            X[pick[4], 0] = lo[0] + 0.4 * cell[0]                     # support wraps
            X[pick[5], :-1] = hi[:-1] - 0.5 * H * cell[:-1]           # h crosses the boundary
    return run, pick if g.dim > 1 else pick[:4], cell


def force(run):
    run.model.accelerations()
    with run.particles.fields("A", "mass") as (A, m):
        return A * m[:, None]


def worst_error(run, pick, cell, energy):
    """max over the picked particles and directions of |FD − m_k A_k| / |m_k A_k|."""
    F = force(run)
    with run.particles.fields("X") as X:
        X0 = X.copy()
    worst = 0.0
    for k in pick:
        for a in range(run.grid.dim):
            h = H * cell[a]
            step = np.zeros(run.grid.dim)
            step[a] = h
            fd = -(energy.change(k, wrap(X0[k] + step, run.grid))
                   - energy.change(k, wrap(X0[k] - step, run.grid))) / (2 * h)
            worst = max(worst, abs(fd - F[k, a]) / np.linalg.norm(F[k]))
    return worst


@pytest.mark.parametrize("name", sorted(CASES))
def test_force_is_minus_energy_gradient(name):
    run, pick, cell = setup(name)
    try:
        E = Energy(run)
        assert worst_error(run, pick, cell, E) <= 1e-6
        E.destroy()
    finally:
        run.destroy()


def test_the_check_sees_a_wrong_force():
    """The same check fails (≥ 1e-3 relative) for a force that is not the gradient: the
    inconsistent smoothing (π instead of Aπ), or an energy without the balance correction."""
    run, pick, cell = setup("2D slice, smoothing")
    try:
        E = Energy(run)
        run.model.consistent = False
        assert worst_error(run, pick, cell, E) >= 1e-3
        E.destroy()
    finally:
        run.destroy()
    run, pick, cell = setup("1D column")
    try:
        E = Energy(run)
        E.c = 0.0
        assert worst_error(run, pick, cell, E) >= 1e-3
        E.destroy()
    finally:
        run.destroy()


@pytest.mark.parametrize("name", sorted(CASES))
def test_energy_change_is_model_energies(name):
    """Energy.change reproduces model.energies() (potential + internal) where those resolve it:
    a step of 0.05 cell changes E by ≥ 1e-10 of E, round-off is ~1e-16 of E (the smoothing
    solved exactly: -smooth_pc_type lu, CG converges in one iteration)."""
    with petsc_options(["-smooth_pc_type", "lu"]):
        run, pick, cell = setup(name)
    try:
        E = Energy(run)
        m = run.model
        _, pot0, int0 = m.energies()
        e0 = pot0 + int0
        with run.particles.fields("X") as X:
            X0 = X.copy()
        for k in pick:
            X1 = wrap(X0[k] + 0.05 * cell, run.grid)
            mine = E.change(k, X1)
            with run.particles.fields("X") as X:
                X[k] = X1
            m.deposit_density()
            _, pot, internal = m.energies()
            with run.particles.fields("X") as X:
                X[k] = X0[k]
            theirs = pot + internal - e0
            assert abs(theirs) > 1e-10 * abs(e0)
            assert abs(mine - theirs) <= 1e-14 * abs(e0), (mine, theirs)
        E.destroy()
    finally:
        run.destroy()
