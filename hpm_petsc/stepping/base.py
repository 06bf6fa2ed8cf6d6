"""What every time stepper shares: failure agreement across ranks and the heating substep.

Failures (a particle leaving the grid, a non-finite state) are agreed on by all ranks (an
allreduce after each stage that can fail) and raised as SimulationError everywhere.  Only a
numerical blow-up blames the time step; a failed smoothing solve gets its own cause.

Heating (3.7) is split around the conservative step: H(Δt/2) ∘ Φ(Δt) ∘ H(Δt/2), H the θ
update at fixed positions, θ_k += h Q(X_k, t)/π*(X_k) with π* of the last force evaluation
(θ_k += h Q(X_k, t) with heating.rate: theta, physics/heating.py)
(π frozen during the substep: the feedback of θ on π inside one substep, of relative size
hQ/(πθ), is first order; the time dependence of Q is treated symmetrically).  The closing half
of one step and the opening half of the next act at the same X and t and are applied as one
H(Δt).  `strang` re-evaluates the force after each heating substep that changed θ (two force
evaluations per step while heating is on); `lagged` keeps the force of the previous
evaluation for the opening kick (one evaluation; first order in the heating term).

`midpoint` (the default; Störmer–Verlet only) puts the heating in the middle of the step
instead: K(Δt/2) D(Δt/2) H(Δt) D(Δt/2) K(Δt/2), a symmetric composition, so second order with
one force evaluation and no grid work of its own.  H(Δt) acts at the mid-drift positions
X_mid = X^{n+1} − (Δt/2) v^{n+1/2} and time t^{n+1/2}: θ_k += Δt Q(X_mid, t^{n+1/2})/P_k, with
π* at the particle at t^{n+1/2} extrapolated along its path from the values the last two
gathers left, P_k = 1.5 π*^n(X_k^n) − 0.5 π*^{n−1}(X_k^{n−1}) (O(Δt²); π*^{−1} := π*^0).  Each
error is O(Δt³) per step.  The values come from the acceleration gather (the same weights:
kernels.accelerations_value) into the swarm fields pi_p and pi_p_prev, which migrate and are
checkpointed with the particles; the substep is kernels/midpoint_heat.py's exponents, after the
migration, and its θ update fused into the deposit of the force evaluation at X^{n+1}
(kernels.deposit_heated: one pass over the particles for both).  θ between steps is θ^n (no
opened half).

Restarts (io/checkpoint.py) store and restore `state()`: the heating flags `stale` and
`_opened` and the migration count; a resumed stepper starts with `start(force=False)` (the
accelerations are restored, not recomputed).  A checkpoint taken at a run's last step holds the
state of a run that goes on (θ after the full H(Δt), `_opened`): step(..., on_open=...) calls
it there before the closing H(Δt/2) is applied instead.
"""
import numpy as np
from mpi4py import MPI

from ..errors import SimulationError
from ..physics.hpm import HeatingFailed, ParticleOffGrid
from ..smoothing import SmoothingFailed
from ..swarm import OutsideGrid

CFL_CAUSE = ("time step too large for the fastest (acoustic) mode — reduce -time_dt, raise "
             "-smoothing_alpha, or lower the column top")
MIDPOINT_FIELDS = ("pi_p", "pi_p_prev")  # π* at the particle from the last two gathers
DRIFT_CAUSE = ("a particle lattice drifting through the grid (mean or thermal wind) is unstable "
               "when the horizontal smoothing length is too short (here α_h = {ratio:.2g} Δx; a "
               "uniform wind needs ~1.5 Δx, the sheared Eady slices 2–5 Δx) — raise "
               "-smoothing_alpha_horizontal, or the time step was too large for the fastest "
               "(acoustic) mode — reduce -time_dt")
SOLVER_CAUSE = ("the smoothing KSP did not converge — check the -smooth_* options "
                "(-smooth_ksp_monitor shows the residuals)")


class Stepper:
    def __init__(self, model, dt, timers, heating=None, splitting="strang"):
        self.model = model
        self.particles = model.particles
        self.grid = model.grid
        self.dt = float(dt)
        self.timers = timers
        self.heating = heating
        self.splitting = splitting
        self.stale = False    # θ changed since the last force evaluation
        self._opened = False  # the next step's opening H(Δt/2) was applied already
        self.comm = self.grid.comm.tompi4py()
        self.migrated = 0  # particles sent to another rank, summed over the run
        self.midpoint = splitting == "midpoint" and heating is not None
        self.cause = CFL_CAUSE  # what a numerical blow-up is blamed on (make_stepper)
        self.sort_every = 0  # Particles.sort_by_cell at the steps n with n % sort_every == 0

    def warm_up(self):
        """Load the compiled kernels of the step (so the first step's timing is a step's)."""

    def start(self, force=True):
        """Accelerations at t = 0 (the one force evaluation the first step reuses); with
        force=False only the kernels are loaded (a restart restores A instead)."""
        self.warm_up()
        if self.heating is not None:
            empty = np.zeros((0, self.grid.dim))
            z = np.zeros(0)
            self.heating.update(z, empty, z, 0.0, 0.5 * self.heating.T, z)
            if self.midpoint:
                self.heating.midpoint(z, empty, np.zeros((0, self.particles.vdim)), self.vmap,
                                      z, z, 0.0, 0.5 * self.heating.T, z)
        if force:
            self.force(0, 0.0)
            if self.midpoint:  # π*^{−1} := π*^0 in the first step
                with self.particles.fields(*MIDPOINT_FIELDS) as (now, prev):
                    prev[...] = now

    def state(self):
        """What the next step depends on besides the particles and the model's Vecs."""
        return dict(stale=bool(self.stale), opened=bool(self._opened),
                    migrated=int(self.migrated))

    def set_state(self, state):
        self.stale = bool(state["stale"])
        self._opened = bool(state["opened"])
        self.migrated = int(state["migrated"])

    def heat(self, h, t, n=0):
        """θ_k += h Q(X_k, t)/π*(X_k)  (3.7), π* from the last force evaluation (h Q with
        heating.rate: theta)."""
        bad = None
        with self.timers("heat"):
            # collective; with rate: theta no π is needed (the same on every rank)
            pi_p = self.model.exner_at_particles() if self.heating.by_exner else None
            with self.particles.fields("X", "theta", "mass") as (X, th, m):
                k = self.heating.update(th, X, pi_p, h, t, m)
                if k >= 0:
                    bad = f"non-positive Exner function {pi_p[k]} at {X[k]} in the heating"
        self.stale = True
        self.agree(bad, n, t)

    def step(self, n, t, last=False, on_open=None):
        """Advance from step n (time t) to n + 1, heating split around the step.

        on_open (last step only): called with the state a run that goes on would have after
        this step (the closing and the next opening half applied as one H(Δt)); then θ is put
        back and the closing H(Δt/2) alone applied, exactly as without on_open.

        Every sort_every steps (by step number, so a resumed run sorts where the uninterrupted
        one did) the particles are first reordered by cell: local, values unchanged."""
        if self.sort_every and n % self.sort_every == 0:
            with self.timers("sort"):
                self.particles.sort_by_cell()
        if self.midpoint:  # the heating is inside advance (midpoint_heat)
            self.advance(n, t)
            if on_open is not None:
                on_open()
            return
        heating = self.heating is not None and (self.heating.active(t) or
                                                self.heating.active(t + self.dt))
        if heating and not self._opened:
            self.heat(0.5 * self.dt, t, n)
        if self.stale and self.splitting == "strang":
            self.force(n, t)
        self.stale = False
        self.advance(n, t)
        self._opened = False
        if heating and last and on_open is not None:
            with self.particles.fields("theta") as th:
                before = th.copy()
            self.heat(self.dt, t + self.dt, n + 1)
            self._opened = True
            on_open()
            with self.particles.fields("theta") as th:
                th[...] = before
            self._opened = False
            self.heat(0.5 * self.dt, t + self.dt, n + 1)
        elif heating:
            self.heat(0.5 * self.dt if last else self.dt, t + self.dt, n + 1)
            self._opened = not last
        elif on_open is not None:
            on_open()

    def close(self, n, t):
        """End a run early at step n (time t) after a step taken as not the last: undo the
        next step's opening half, θ −= (Δt/2) Q/π* (equal to the closing half alone up to
        round-off).  For an interrupted run's final output, after its checkpoint."""
        if self._opened:
            self.heat(-0.5 * self.dt, t, n)
            self._opened = False

    def advance(self, n, t):
        raise NotImplementedError

    def refresh(self, n, t):
        """Bring A up to date with θ for a diagnostic (strang only: the step would do the same
        evaluation next; lagged keeps its lagged force, so its diagnostics see that one)."""
        if self.stale and self.splitting == "strang":
            self.force(n, t)
            self.stale = False
        elif self.stale:
            self.model.deposit_density()

    def migrate(self):
        with self.timers("migrate"):
            self.migrated += self.particles.migrate()

    def midpoint_heat(self, n, t):
        """The heating of the midpoint step from t, after the drift and the migration (X =
        X^{n+1}, V = v^{n+1/2}): the Gaussians at the mid-drift positions, as the `heat`
        argument of force(), which applies H(Δt) in the deposit's pass (kernels.deposit_heated:
        θ_k += Δt Q(X_mid, t^{n+1/2})/P, π*^n into pi_p_prev).  None when the heating is off at
        t^{n+1/2} (then π*^n is moved into pi_p_prev here).  No grid work, no collective."""
        tm = t + 0.5 * self.dt
        with self.timers("heat"):
            if not self.heating.active(tm):
                with self.particles.fields(*MIDPOINT_FIELDS) as (now, prev):
                    prev[...] = now
                return None
            P = None
            if not self.heating.by_exner:  # rate: theta (physics/heating.py)
                with self.particles.fields(*MIDPOINT_FIELDS) as (now, prev):
                    P = self.heating.extrapolated(now, prev)
            with self.particles.fields("X", "V", "mass") as (X, V, m):
                G = self.heating.exponents(X, V, self.vmap, self.dt, m, P)
        return (G, self.heating.amplitude(self.dt, tm)) + MIDPOINT_FIELDS

    def force(self, n, t, kick=None, heat=None):
        """model.accelerations() with every failure agreed on by all ranks (and π* at the
        particles into pi_p for the midpoint heating; kick = (h, vmap): the closing kick in
        the same pass; heat: midpoint_heat's, applied in the deposit's pass)."""
        bad, cause = None, self.cause
        try:
            self.model.accelerations(MIDPOINT_FIELDS[0] if self.midpoint else None, kick, heat)
        except HeatingFailed as exc:
            bad = str(exc)
        except (ParticleOffGrid, OutsideGrid) as exc:
            bad = f"particle {getattr(exc, 'where', '')} outside this rank's grid"
        except SmoothingFailed as exc:  # not RuntimeError: that would catch PETSc.Error too
            bad, cause = f"smoothing solve failed ({exc})", SOLVER_CAUSE
        self.agree(bad, n, t, cause)

    def agree(self, bad, n, t, cause=None):
        """Collective: if any rank saw a failure, every rank raises the same SimulationError."""
        cause = cause or self.cause
        flag = self.comm.allreduce(0 if bad is None else 1, op=MPI.SUM)
        if flag:
            msgs = [m for m in self.comm.allgather(None if bad is None else (bad, cause)) if m]
            raise SimulationError(n, t, msgs[0][0], msgs[0][1])
