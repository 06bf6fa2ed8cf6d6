"""The HPM truncation of Euler's equations (§3.2.2), in d = 1, 2, 3 (vertical = last direction).

    µ_i   = (1/(γ_i ρ0T0)) Σ_k m_k θ_k ψ_i(X_k)                         (3.8)
    µ̃     = A µ,  A ≈ (1 − α²∇²)⁻¹  (identity when α = 0)               (3.11)
    π_i   = c_p µ̃_i^{R/c_v}
    dv_k/dt = −θ_k Σ_i π*_i ∇ψ_i(X_k) − g k,   π* = A π + c            (3.9), f = 0
    E     = ½ Σ_k m_k |v_k|² + g Σ_k m_k k·X_k + Σ_i γ_i [e(µ̃_i) + ρ0T0 c_i µ_i]

c_i = π⁰_i − (Aπ(0))_i is the balance correction of §3.2.4 (absent unless the case asks for
it): at t = 0, π* = π⁰ exactly, whatever the smoothing does near walls.  The force is the
exact gradient of E: the internal energy of µ̃ = Aµ gives Γ⁻¹AᵀΓπ = Aπ because ΓA is
symmetric (smoothing.py) — hence the second smoothing solve, applied to π — and the linear
correction term, written with the unsmoothed µ, gives c itself.
"""
import numpy as np

from ..kernels import kernel_set
from .exner import Thermo


class ParticleOffGrid(Exception):
    def __init__(self, index, where):
        self.index = index
        self.where = where


class HeatingFailed(Exception):
    """The midpoint heating fused into the deposit met a non-positive extrapolated Exner
    function (message: the value and the position)."""


class HPMModel:
    def __init__(self, grid, particles, physics, timers, smoothing=None):
        self.grid = grid
        self.particles = particles
        self.thermo = Thermo(physics.cp, physics.R, physics.kappa, physics.p0)
        self.g = float(physics.g)
        self.timers = timers
        self.smoother = None
        self.consistent = smoothing is None or smoothing.consistent
        if smoothing is not None and smoothing.on:  # α = 0: no KSP at all
            from ..smoothing import HelmholtzSmoother
            self.smoother = HelmholtzSmoother(grid, smoothing.lengths(grid.dim),
                                              levels=smoothing.levels,
                                              rtol=smoothing.rtol, prefix="smooth_",
                                              solver=smoothing.solver)
        self.mu_raw = grid.global_vec()
        self.mu = grid.global_vec() if self.smoother else self.mu_raw   # µ̃
        self.pi = grid.global_vec()
        self.pi_smooth = grid.global_vec() if self.smoother else None   # Aπ
        self.pi_star = grid.global_vec()          # Aπ + c: the field the particles feel
        self.correction = None  # global Vec c_i, or None
        self._q = np.zeros(0)
        self._no_v, self._no_val = np.zeros((0, 1)), np.zeros(0)  # "not wanted" arguments
        self._no_map = np.zeros(0, dtype=np.int64)
        self.kernels = kernel_set(grid.dim, grid.order)  # unrolled where (d, order) has one
        # the particles' runs by cell, found by the deposit and used again by the gather
        self._runs = self.kernels.runs() if self.kernels.runs else None
        self._runs_kw = {"runs": self._runs} if self._runs else {}

    # -- (3.8), (3.11) -------------------------------------------------------------------
    def deposit_density(self, heat=None):
        """µ̃ from the particles (ghost contributions summed across ranks, then smoothed).

        heat = (G, amp, now, prev): first the midpoint heating's θ update θ_k += amp (G_k −
        G_{n+k})/(1.5 π_now − 0.5 π_prev), π_prev ← π_now (now, prev: swarm field names), in
        the same pass as the deposit (kernels.deposit_heated); HeatingFailed if the
        extrapolated π* is not positive."""
        g = self.grid
        if self._runs:
            self._runs.forget()  # found again below, for these positions
        with self.timers("deposit"):
            local = g.local
            local.set(0.0)
            names = ("X", "mass", "theta") + (tuple(heat[2:]) if heat else ())
            with self.particles.fields(*names) as arrays:
                X, m, th = arrays[:3]
                if self._q.shape[0] != m.shape[0]:
                    self._q = np.zeros(m.shape[0])
                if heat:
                    G, amp, now, prev = heat[0], heat[1], arrays[3], arrays[4]
                else:
                    G, amp, now, prev = self._no_val, 0.0, self._no_val, self._no_val
                scale = 1.0 / self.thermo.rho0T0 if self.thermo.rho0T0 != 1.0 else 1.0
                bad = self.kernels.deposit_heated(X, m, th, scale, G, now, prev, amp,
                                                  *g.kernel_args(), local.getArray(), self._q,
                                                  **self._runs_kw)
                off = None
                if bad >= 0:
                    p = 1.5 * now[bad] - 0.5 * prev[bad] if heat else 1.0
                    off = (HeatingFailed(f"non-positive extrapolated Exner function {p} at "
                                         f"{X[bad]} in the heating") if not p > 0.0 else
                           ParticleOffGrid(bad, X[bad].copy()))
            g.add_local_to_global(local, self.mu_raw)  # collective: reached on every rank
            self.mu_raw.pointwiseDivide(self.mu_raw, g.gamma)
        if self.smoother:
            with self.timers("smooth"):
                self.smoother.apply(self.mu_raw, self.mu)
        if off is not None:
            raise off
        return self.mu

    def exner(self):
        with self.timers("exner"):
            self.grid.owned(self.pi)[...] = self.thermo.exner(self.grid.owned(self.mu))
        return self.pi

    def set_balance_correction(self, pi0):
        """c_i = π⁰_i − (Aπ(0))_i (§3.2.4); call after the initial deposit_density/exner."""
        self.correction = None
        smoothed = self.effective_exner()
        self.correction = self.grid.global_vec()
        self.correction.waxpy(-1.0, smoothed, pi0)

    def effective_exner(self):
        """π* = Aπ + c on the grid (after exner())."""
        smoothed = self.pi
        if self.smoother and self.consistent:
            with self.timers("smooth"):
                self.smoother.apply(self.pi, self.pi_smooth)  # warm start: last Aπ
            smoothed = self.pi_smooth
        if self.correction is not None:
            self.pi_star.waxpy(1.0, smoothed, self.correction)
        else:
            smoothed.copy(self.pi_star)
        return self.pi_star

    # -- (3.9) ---------------------------------------------------------------------------
    def accelerations(self, value_field=None, kick=None, heat=None):
        """A_k = −θ_k Σ_i π*_i ∇ψ_i(X_k) − g k for the local particles (deposit included);
        with value_field (a swarm scalar field's name) also π*(X_k) into it, from the same
        weights (the midpoint heating of stepping/base.py); with kick = (h, vmap) also
        V[k, vmap[a]] += h A[k, a] in the same pass (Störmer–Verlet's closing kick); heat:
        the midpoint heating fused into the deposit (deposit_density).

        Every collective is reached on every rank even when a particle is off the grid; the
        ParticleOffGrid (or HeatingFailed) is raised at the end."""
        off = None
        try:
            self.deposit_density(heat)
        except (ParticleOffGrid, HeatingFailed) as exc:
            off = exc
        self.exner()
        src = self.effective_exner()
        g = self.grid
        with self.timers("gather"):
            local = g.to_local(src)
            names = ("X", "theta", "A") + (("V",) if kick else ()) + \
                ((value_field,) if value_field else ())
            with self.particles.fields(*names) as arrays:
                X, th, A = arrays[:3]
                field = local.getArray(readonly=True)
                if value_field or kick:
                    V = arrays[3] if kick else self._no_v
                    val = arrays[-1] if value_field else self._no_val
                    h, vmap = kick if kick else (0.0, self._no_map)
                    bad = self.kernels.accelerations_value(X, field, th, self.g,
                                                           *g.kernel_args(), A, val, V, h, vmap,
                                                           **self._runs_kw)
                else:
                    bad = self.kernels.accelerations(X, field, th, self.g, *g.kernel_args(), A)
                if bad >= 0 and off is None:
                    off = ParticleOffGrid(bad, X[bad].copy())
        if self._runs:
            self._runs.forget()  # the particles move before the next deposit
        if off is not None:
            raise off

    def exner_at_particles(self):
        """π*(X_k) = Σ_i π*_i ψ_i(X_k) from the last force evaluation (local particles)."""
        with self.particles.fields("X") as X:
            return self.interpolate(self.pi_star, X)

    def frozen_field_gradient(self, field, X):
        """Σ_i field_i ∇ψ_i(X) for this rank's positions X (collective: ghost update)."""
        g = self.grid
        local = g.to_local(field)
        grad = np.zeros(X.shape)
        bad = self.kernels.gradient(X, local.getArray(readonly=True), *g.kernel_args(), grad)
        if bad >= 0:
            raise ParticleOffGrid(bad, X[bad].copy())
        return grad

    def interpolate(self, field, X):
        """Σ_i field_i ψ_i(X_k) for this rank's positions X (collective: ghost update)."""
        return self._gather(self.kernels.interpolate, field, X)

    def second_z(self, field, X):
        """Σ_i field_i ∂²_Z ψ_i(X_k) (collective): ω² = θ·this is the buoyancy frequency²."""
        return self._gather(self.kernels.second_z, field, X)

    def _gather(self, kernel, field, X):
        g = self.grid
        local = g.to_local(field)
        val = np.zeros(X.shape[0])
        bad = kernel(X, local.getArray(readonly=True), *g.kernel_args(), val)
        if bad >= 0:
            raise ParticleOffGrid(bad, X[bad].copy())
        return val

    # -- energy --------------------------------------------------------------------------
    def energies(self):
        """(kinetic, potential, internal) energies, summed over ranks.  Uses the current µ̃."""
        comm = self.grid.comm.tompi4py()
        with self.particles.fields("X", "V", "mass") as (X, V, m):
            kin = 0.5 * float(np.dot(m, np.einsum("kd,kd->k", V, V)))  # all of (u, v, w)
            pot = self.g * float(np.dot(m, X[:, -1]))
        g = self.grid
        mu = g.owned(self.mu)
        dens = self.thermo.internal_energy_density(mu)
        if self.correction is not None:  # with the unsmoothed µ (see the module docstring)
            dens = dens + self.thermo.rho0T0 * g.owned(self.correction) * g.owned(self.mu_raw)
        internal = float(np.sum(g.owned(g.gamma) * dens))
        kin, pot, internal = comm.allreduce(np.array([kin, pot, internal]))
        return float(kin), float(pot), float(internal)

    def destroy(self):
        vecs = {id(v): v for v in (self.mu_raw, self.mu, self.pi, self.pi_smooth, self.pi_star,
                                   self.correction) if v is not None}
        for v in vecs.values():
            v.destroy()
        if self.smoother:
            self.smoother.destroy()
