"""Störmer–Verlet (kick–drift–kick) for (3.9)–(3.10): one force evaluation per step.

    v^{n+1/2} = v^n + ½Δt a(X^n)
    X^{n+1}   = X^n + Δt v^{n+1/2}          (elastic reflection at walls, wrap when periodic)
    v^{n+1}   = v^{n+1/2} + ½Δt a(X^{n+1})

Symplectic and time-reversible, so the modified energy of physics/hpm.py is conserved to
O(Δt²) with no drift.  Failures (a particle leaving the grid, a non-finite state, a failed
smoothing solve) are agreed on by all ranks (an allreduce after each stage that can fail) and
raised as SimulationError everywhere.
"""
import numpy as np
from mpi4py import MPI

from .errors import SimulationError
from .kernels.particle_mesh import kick, kick_drift
from .physics.hpm import ParticleOffGrid
from .swarm import OutsideGrid

CFL_CAUSE = ("time step too large for the fastest (acoustic) mode — reduce -time_dt, raise "
             "-smoothing_alpha, or lower the column top")


class StormerVerlet:
    """Kick–drift–kick; with heating, the splitting H(Δt/2) ∘ SV(Δt) ∘ H(Δt/2) where H is the θ
    update of (3.7) at fixed positions, θ_k += h Q(X_k, t)/π*(X_k) with π* of the last force
    evaluation (π frozen during the substep: the feedback of θ on π inside one substep, of
    relative size hQ/(πθ), is first order; the time dependence of Q is treated symmetrically).
    With `strang` the force is re-evaluated after each heating substep that changed θ (only in
    cases with heating, only while it is active)."""

    def __init__(self, model, dt, timers, heating=None, splitting="strang"):
        self.heating = heating
        self.splitting = splitting
        self._stale = False   # θ changed since the last force evaluation
        self._opened = False  # the next step's opening H(Δt/2) was applied already
        self.model = model
        self.particles = model.particles
        self.grid = model.grid
        self.dt = float(dt)
        self.timers = timers
        self.comm = self.grid.comm.tompi4py()
        self.migrated = 0  # particles sent to another rank, summed over the run

    def start(self):
        """Accelerations at t = 0 (the one force evaluation the first step reuses); loads the
        compiled push kernels now, so that the first step's timing is a step's."""
        g = self.grid
        empty = np.zeros((0, g.dim))
        kick_drift(empty, empty.copy(), empty.copy(), 0.0, 0.0, g.lower, g.upper, g.periodic)
        kick(empty, empty.copy(), 0.0)
        if self.heating is not None:
            self.heating.update(np.zeros(0), empty, np.zeros(0), 0.0, 0.5 * self.heating.T)
        self._checked(self.model.accelerations, 0, 0.0)

    def heat(self, h, t, n=0):
        """θ_k += h Q(X_k, t)/π*(X_k)  (3.7), π* from the last force evaluation."""
        bad = None
        with self.timers("heat"):
            pi_p = self.model.exner_at_particles()  # collective
            with self.particles.fields("X", "theta") as (X, th):
                k = self.heating.update(th, X, pi_p, h, t)
                if k >= 0:
                    bad = f"non-positive Exner function {pi_p[k]} at {X[k]} in the heating"
        self._stale = True
        self._agree(bad, n, t)

    def step(self, n, t, last=False):
        """Advance from step n (time t) to n + 1.

        With heating: H(Δt/2) SV H(Δt/2) per step; the closing half of one step and the
        opening half of the next act at the same X and t and are applied as one H(Δt).
        `splitting = "strang"` re-evaluates the force after each heating substep (two force
        evaluations per step while heating is on); "lagged" keeps the force of the previous
        evaluation for the opening kick (one evaluation; first order in the heating term)."""
        heating = self.heating is not None and (self.heating.active(t) or
                                                self.heating.active(t + self.dt))
        if heating and not self._opened:
            self.heat(0.5 * self.dt, t, n)
        if self._stale and self.splitting == "strang":
            self._checked(self.model.accelerations, n, t)
        self._stale = False
        self._advance(n, t)
        self._opened = False
        if heating:
            self.heat(0.5 * self.dt if last else self.dt, t + self.dt, n + 1)
            self._opened = not last

    def _advance(self, n, t):
        """One Störmer–Verlet step of (3.9)–(3.10)."""
        g = self.grid
        half = 0.5 * self.dt
        bad = None
        with self.timers("push"):
            with self.particles.fields("X", "V", "A") as (X, V, A):
                k = kick_drift(X, V, A, half, self.dt, g.lower, g.upper, g.periodic)
                if k >= 0:
                    bad = (f"a particle at {np.array2string(X[k], precision=4)} with velocity "
                           f"{np.array2string(V[k], precision=4)} left the grid in one step")
        self._agree(bad, n + 1, t + self.dt)
        with self.timers("migrate"):
            self.migrated += self.particles.migrate()
        self._checked(self.model.accelerations, n + 1, t + self.dt)
        with self.timers("push"):
            with self.particles.fields("V", "A") as (V, A):
                kick(V, A, half)

    def _checked(self, fn, n, t):
        bad = None
        try:
            fn()
        except (ParticleOffGrid, OutsideGrid) as exc:
            bad = f"particle {getattr(exc, 'where', '')} outside this rank's grid"
        except RuntimeError as exc:  # the smoothing KSP diverged (same verdict on all ranks)
            bad = f"smoothing solve failed ({exc})"
        self._agree(bad, n, t)

    def _agree(self, bad, n, t):
        """Collective: if any rank saw a failure, every rank raises the same SimulationError."""
        flag = self.comm.allreduce(0 if bad is None else 1, op=MPI.SUM)
        if flag:
            msgs = [m for m in self.comm.allgather(bad) if m]
            raise SimulationError(n, t, msgs[0], CFL_CAUSE)


def max_speed(particles, comm):
    """max |v_k| over the massive particles (massless probes excluded), all ranks."""
    with particles.fields("V", "mass") as (V, m):
        speed2 = np.einsum("kd,kd->k", V, V)[m > 0]
        local = float(np.sqrt(np.max(speed2))) if speed2.shape[0] else 0.0
    return comm.tompi4py().allreduce(local, op=MPI.MAX)


def make_stepper(name, model, dt, timers, heating=None, splitting="strang"):
    """The integrator named in the case (integrator.name)."""
    if name == "verlet":
        return StormerVerlet(model, dt, timers, heating, splitting)
    from .explicit_rk import ExplicitRK
    return ExplicitRK(name, model, dt, timers, heating)
