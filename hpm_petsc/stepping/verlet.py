"""Störmer–Verlet (kick–drift–kick) for (3.9)–(3.10): one force evaluation per step.

    v^{n+1/2} = v^n + ½Δt a(X^n)
    X^{n+1}   = X^n + Δt v^{n+1/2}          (elastic reflection at walls, wrap when periodic)
    v^{n+1}   = v^{n+1/2} + ½Δt a(X^{n+1})

Symplectic and time-reversible, so the modified energy of physics/hpm.py is conserved to
O(Δt²) with no drift.  With rotation the drift is the Coriolis drift of stepping/rotation.py
(still one force evaluation, symmetric, symplectic for the magnetic two-form); without it the
kick and drift are one fused pass.  The midpoint heating (stepping/base.py) acts after the
drift and the migration, in the deposit's pass of the force evaluation at X^{n+1}.
"""
import numpy as np

from ..kernels import push
from .base import Stepper


class StormerVerlet(Stepper):
    def __init__(self, model, dt, timers, heating=None, splitting="strang", rotation=None):
        super().__init__(model, dt, timers, heating, splitting)
        self.rotation = rotation
        # the y-displacements a slice with ∂b/∂y advances in its drift (stepping/rotation.py)
        self.tracked = ("y_disp",) if rotation is not None and rotation.baroclinic else ()
        p = self.particles
        self.vmap = np.array([0, 2] if p.vdim == 3 and p.dim == 2 else range(p.dim),
                             dtype=np.int64)

    def warm_up(self):
        g = self.grid
        X, A = np.zeros((0, g.dim)), np.zeros((0, g.dim))
        V = np.zeros((0, self.particles.vdim))
        push.kick_drift(X, V, A, 0.0, 0.0, g.lower, g.upper, g.periodic, self.vmap)
        push.kick(V, A, 0.0, self.vmap)
        if self.rotation is not None:
            self.rotation.drift(X, V, g.lower, g.upper, g.periodic, self.vmap)

    def advance(self, n, t):
        """One Störmer–Verlet step of (3.9)–(3.10)."""
        g = self.grid
        half = 0.5 * self.dt
        bad = None
        with self.timers("push"):
            with self.particles.fields("X", "V", "A", *self.tracked) as (X, V, A, *Y):
                if self.rotation is None:
                    k = push.kick_drift(X, V, A, half, self.dt, g.lower, g.upper, g.periodic,
                                        self.vmap)
                else:
                    push.kick(V, A, half, self.vmap)
                    k = self.rotation.drift(X, V, g.lower, g.upper, g.periodic, self.vmap,
                                            *Y)
                if k >= 0:
                    bad = (f"a particle at {np.array2string(X[k], precision=4)} with velocity "
                           f"{np.array2string(V[k], precision=4)} left the grid in one step")
        self.agree(bad, n + 1, t + self.dt)
        if self.tracked:
            self.rotation.baroclinic_theta(self.particles)
        self.migrate()
        heat = self.midpoint_heat(n, t) if self.midpoint else None
        # the midpoint heating in the deposit's pass, the closing kick in the gather's
        self.force(n + 1, t + self.dt, kick=(half, self.vmap), heat=heat)
