"""Explicit, non-symplectic Runge–Kutta (Heun, RK4) for (3.9)–(3.10): the reference methods of
the integrator study (scripts/study_integrators.py).  Not for production: they do not conserve the
modified energy, and wall reflection inside a stage is only a position fold.  No rotation and
no 2.5D velocity (the schema refuses both).

Stage i: X_i = X0 + c_i h V_{i−1}, V_i = V0 + c_i h A_{i−1}, A_i = a(X_i); then
X1 = X0 + h Σ b_i V_i, V1 = V0 + h Σ b_i A_i.  Every stage migrates the particles (all swarm
fields move together) and evaluates the force once: Heun 2, RK4 4 force evaluations per step.
"""

from ..kernels.particle_mesh import displace
from .base import Stepper

TABLEAUS = {
    "heun": ((0.0, 1.0), (0.5, 0.5)),
    "rk4": ((0.0, 0.5, 0.5, 1.0), (1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6)),
}
EXTRA_FIELDS = ("X0", "V0", "SX", "SV")


class ExplicitRK(Stepper):
    def __init__(self, name, model, dt, timers, heating=None):
        super().__init__(model, dt, timers, heating=heating, splitting="strang")
        self.c, self.b = TABLEAUS[name]
        self.name = name

    def _place(self, X, X0, D, h):
        g = self.grid
        k = displace(X, X0, D, h, g.lower, g.upper, g.periodic, False)
        return None if k < 0 else f"a particle at {X0[k]} left the grid in one stage"

    def advance(self, n, t):
        """One explicit RK step (heating, if any, is split around it by step())."""
        h = self.dt
        with self.timers("push"):
            with self.particles.fields("X", "V", "A", "X0", "V0", "SX", "SV") as \
                    (X, V, A, X0, V0, SX, SV):
                X0[...] = X
                V0[...] = V
                SX[...] = self.b[0] * V
                SV[...] = self.b[0] * A
        for c, b in zip(self.c[1:], self.b[1:]):
            with self.timers("push"):
                with self.particles.fields("X", "V", "A", "X0", "V0") as (X, V, A, X0, V0):
                    bad = self._place(X, X0, V, c * h)
                    V[...] = V0 + (c * h) * A
            self.agree(bad, n + 1, t + h)
            self.migrate()
            self.force(n + 1, t + c * h)
            with self.timers("push"):
                with self.particles.fields("V", "A", "SX", "SV") as (V, A, SX, SV):
                    SX += b * V
                    SV += b * A
        with self.timers("push"):
            with self.particles.fields("X", "V", "X0", "V0", "SX", "SV") as (X, V, X0, V0, SX, SV):
                bad = self._place(X, X0, SX, h)
                V[...] = V0 + h * SV
        self.agree(bad, n + 1, t + h)
        self.migrate()
        self.force(n + 1, t + h)
