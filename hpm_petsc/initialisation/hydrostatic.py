"""The hydrostatically balanced background of §3.2.4, in d = 1, 2, 3, for any scene.

    grid values   π⁰_i = π⁰(x_i), by default a + 1/max(z, z_min)²  (a = column.pi_offset = 10;
                  a scene may add horizontal variation, through its pi0)
    particles     Z_k(0) = z_start + k·s·Δz, k = 1, 2, … below z_end (paper: z_start = 1/2,
                  s = 1/4); horizontally a lattice of `per_cell` points per cell per direction
    masses        m_k θ_k = ρ0T0 µ⁰(X_k) V_k,  µ⁰ = (π⁰/c_p)^{c_v/R}: µ_i ≈ µ⁰(x_i)
    correction    c = π⁰ − Aπ(µ̃(0)), so the force field π* = Aπ + c equals π⁰ at t = 0
    θ_k           from hydrostatic balance (3.15) against π* itself: θ_k ∂_Z π*(X_k) = −g
    m_k           = (m_k θ_k)/θ_k
Each rank generates only the lattice points in its own cells (no rank builds the global
lattice); a particle's gid is its index in the global lattice (x slowest, z fastest), so runs
on any number of ranks hold the same particles.
"""
import numpy as np
from mpi4py import MPI

from ..errors import CaseError
from ..swarm import OutsideGrid
from .profiles import paper_exner


def column_pi0(X, column):
    """π⁰(x) = a + 1/max(z, z_min)² at positions X (n, d): the paper's profile."""
    return paper_exner(X[:, -1], column)


def vertical_levels(c, dz, top):
    """Z_k(0) = z_start + k·spacing·Δz (k ≥ 1) below z_end (c: the case's column section, dz
    the vertical cell size, top the grid's top): the global list of heights, and the step."""
    step = c.spacing * dz
    kmax = int(np.floor((top - c.z_start) / step))
    z = c.z_start + step * np.arange(1, kmax + 1)
    return z[z < (c.z_end if c.z_end is not None else top)], step


def layer_weights(case):
    """The lattice's particles per cell layer of the vertical direction (before any grid
    exists: from the case alone), for Grid's balanced decomposition."""
    g, c = case.grid, case.column
    dz = (g.upper[-1] - g.lower[-1]) / g.cells[-1]
    z, _ = vertical_levels(c, dz, g.upper[-1])
    j = np.clip(np.floor((z - g.lower[-1]) / dz).astype(np.int64), 0, g.cells[-1] - 1)
    return np.bincount(j, minlength=g.cells[-1]).astype(float)


def _owned(coord, grid, a):
    """Mask of 1D coordinates whose cell (computed as kernels.owner_cells does) is this
    rank's in direction a."""
    s = (coord - grid.lower[a]) * grid.inv_h[a]
    j = np.floor(s).astype(np.int64)
    if grid.periodic[a]:
        j %= grid.cells[a]
    else:
        j = np.minimum(j, grid.cells[a] - 1)
    return (j >= grid.cell_first[a]) & (j < grid.cell_last[a])


def local_lattice(case, grid):
    """This rank's lattice points X (n, d), their global ids, the particle volume and the
    global count of lattice points."""
    c = case.column
    z, volume = vertical_levels(c, grid.h[-1], grid.upper[-1])
    axes, index, sizes = [], [], []
    for a in range(grid.dim - 1):
        n = int(grid.cells[a]) * c.per_cell
        x = grid.lower[a] + (np.arange(n) + 0.5) * (grid.h[a] / c.per_cell)
        mine = _owned(x, grid, a)
        axes.append(x[mine])
        index.append(np.nonzero(mine)[0])
        sizes.append(n)
        volume *= grid.h[a] / c.per_cell
    mine = _owned(z, grid, grid.dim - 1)
    axes.append(z[mine])
    index.append(np.nonzero(mine)[0])
    sizes.append(len(z))
    mesh = np.meshgrid(*axes, indexing="ij")
    X = np.stack([m.ravel() for m in mesh], axis=1)
    ids = np.meshgrid(*index, indexing="ij")
    gid = np.zeros(X.shape[0], dtype=np.int64)
    for a, i in enumerate(ids):
        gid = gid * sizes[a] + i.ravel()
    return X, gid.astype(float), volume, int(np.prod(sizes))


def node_points(grid):
    """Coordinates (n, d) of the owned grid nodes in the order of grid.owned() (z slowest)."""
    mesh = np.broadcast_arrays(*grid.owned_mesh())
    return np.stack([m.ravel() for m in mesh], axis=1)


def pi0_field(grid, pi0):
    """Global Vec of π⁰_i = pi0(x_i) on the grid nodes."""
    vec = grid.global_vec()
    grid.owned(vec)[...] = pi0(node_points(grid)).reshape(grid.owned_shape)
    return vec


def balanced_theta(model, field, X, g):
    """θ_k = −g / ∂_Z field(X_k): hydrostatic balance (3.15) against `field`."""
    return -g / model.frozen_field_gradient(field, X)[:, -1]


class Background:
    """Builds the balanced particles of a scene on run.particles (collective).

    pi0: callable (n, d) positions → π⁰ values (the scene's profile)."""

    def __init__(self, run, pi0):
        case, grid, model, particles = run.case, run.grid, run.model, run.particles
        self.pi0 = pi0_field(grid, pi0)
        X, gid, volume, self.n_massive = local_lattice(case, grid)
        mpi = run.mpi
        zlo = mpi.allreduce(float(X[:, -1].min()) if len(X) else np.inf, op=MPI.MIN)
        zhi = mpi.allreduce(float(X[:, -1].max()) if len(X) else -np.inf, op=MPI.MAX)
        self.z_range = (zlo, zhi)
        # m_k θ_k = ρ0T0 µ⁰(X_k) V_k: a deposit of the target density, independent of θ
        q = model.thermo.rho0T0 * model.thermo.density_from_exner(pi0(X)) * volume
        particles.add(X, np.zeros((len(q), particles.vdim)), q, np.ones(len(q)), gid)
        model.deposit_density()
        model.exner()
        field = self.pi0
        if case.column.balance_correction:
            model.set_balance_correction(self.pi0)
            field = model.effective_exner()
        elif model.smoother is not None:
            field = model.effective_exner()
        self.field = field
        g = case.physics.g
        with particles.fields("X", "mass", "theta") as (Xl, m, th):
            th[:] = balanced_theta(model, field, Xl, g)
            m[:] = q / th
            ok = bool(np.all(np.isfinite(th) & (th > 0)))
            worst = -np.inf if ok else float(
                Xl[np.argmin(np.where(np.isfinite(th), th, -np.inf)), -1])
        if not mpi.allreduce(ok, op=MPI.LAND):
            z = mpi.allreduce(worst, op=MPI.MAX)
            raise CaseError(None, "column.z_end", f"no hydrostatic balance near z = {z:.4g} "
                            "(∂π*/∂z ≥ 0 there, e.g. next to the wall); end the column lower")
        self._add_probes(run)

    def _add_probes(self, run):
        """Massless test particles: θ from balance at the equilibrium position (computed by
        the rank that owns it), started displaced vertically by dz."""
        case, grid, particles = run.case, run.grid, run.particles
        d = grid.dim
        P = np.zeros((len(case.probes), d))
        dz = np.zeros(len(case.probes))
        for n, p in enumerate(case.probes):
            if d > 1:
                P[n, :-1] = p.x if p.x else 0.5 * (grid.lower[:-1] + grid.upper[:-1])
            P[n, -1] = p.z
            dz[n] = p.dz
        self.n_probes = P.shape[0]
        self.probe_equilibrium = P
        self.probe_theta = np.zeros(self.n_probes)
        if not self.n_probes:
            return
        eq_mine = particles.owners(P) == particles.rank
        theta = np.zeros(self.n_probes)
        theta[eq_mine] = balanced_theta(run.model, self.field, P[eq_mine], case.physics.g)
        self.probe_theta = run.mpi.allreduce(theta)
        Pd = P.copy()
        Pd[:, -1] += dz
        pm = particles.owners(Pd) == particles.rank
        particles.add(Pd[pm], np.zeros((pm.sum(), particles.vdim)), np.zeros(pm.sum()),
                      self.probe_theta[pm], self.n_massive + np.nonzero(pm)[0].astype(float))

    def destroy(self):
        self.pi0.destroy()


def perturb(run):
    """The case's smooth perturbation of the massive particles (vertical velocity or
    displacement  A sin(mπ (Z − z_lo)/(z_hi − z_lo)) · cos(2π kx x/L_x)), then migrate."""
    p = run.case.perturbation
    if p.kind == "none":
        return
    lo, hi = run.background.z_range
    grid = run.grid
    with run.particles.fields("X", "V", "mass") as (X, V, m):
        massive = m > 0
        f = p.amplitude * np.sin(p.mode * np.pi * (X[massive, -1] - lo) / (hi - lo))
        if p.kx and grid.dim > 1:
            Lx = grid.upper[0] - grid.lower[0]
            f = f * np.cos(2.0 * np.pi * p.kx * (X[massive, 0] - grid.lower[0]) / Lx)
        if p.kind == "velocity":
            V[massive, -1] += f
        else:
            X[massive, -1] += f
    migrate_displaced(run, "perturbation.amplitude")


def migrate_displaced(run, key):
    """Migrate after an initial displacement (collective); particles moved off the grid are
    the case's error at `key` (exit 2), not a blow-up."""
    try:
        run.particles.migrate()
        if run.mpi.size == 1:
            with run.particles.fields("X") as X:
                run.particles.owners(X)
    except OutsideGrid:
        raise CaseError(None, key, "the displacement moves particles off the grid; use a "
                        "smaller amplitude") from None
