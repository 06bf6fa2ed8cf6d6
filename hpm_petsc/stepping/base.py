"""What every time stepper shares: failure agreement across ranks and the heating substep.

Failures (a particle leaving the grid, a non-finite state) are agreed on by all ranks (an
allreduce after each stage that can fail) and raised as SimulationError everywhere.  Only a
numerical blow-up blames the time step; a failed smoothing solve gets its own cause.

Heating (3.7) is split around the conservative step: H(Δt/2) ∘ Φ(Δt) ∘ H(Δt/2), H the θ
update at fixed positions, θ_k += h Q(X_k, t)/π*(X_k) with π* of the last force evaluation
(π frozen during the substep: the feedback of θ on π inside one substep, of relative size
hQ/(πθ), is first order; the time dependence of Q is treated symmetrically).  The closing half
of one step and the opening half of the next act at the same X and t and are applied as one
H(Δt).  `strang` re-evaluates the force after each heating substep that changed θ (two force
evaluations per step while heating is on); `lagged` keeps the force of the previous
evaluation for the opening kick (one evaluation; first order in the heating term).

`midpoint` (the default; Störmer–Verlet only) puts the heating in the middle of the step
instead: K(Δt/2) D(Δt/2) H(Δt) D(Δt/2) K(Δt/2), a symmetric composition, so second order with
one force evaluation.  H(Δt) at the mid-drift positions X^{n+1/2} and time t^{n+1/2} is
evaluated at X^{n+1} by one Taylor step back along the drift velocity,
f(X^{n+1/2}) = f(X^{n+1}) − (Δt/2) v^{n+1/2}·∇f + O(Δt²), f = Q/π*, with π* at t^{n+1/2}
extrapolated on the grid, P = 1.5 π*^n − 0.5 π*^{n−1} (O(Δt²); P = π*^0 in the first step):
each term's error is O(Δt³) per step.  The update is fused into the deposit of the one force
evaluation (kernels/heat_deposit.py: same spline weights), so heating costs one extra
field read per particle and no substep of its own; θ between steps is θ^n (no opened half).

Restarts (io/checkpoint.py) store and restore `state()`: the heating flags `stale` and
`_opened` and the migration count; a resumed stepper starts with `start(force=False)` (the
accelerations are restored, not recomputed).  A checkpoint taken at a run's last step holds the
state of a run that goes on (θ after the full H(Δt), `_opened`): step(..., on_open=...) calls
it there before the closing H(Δt/2) is applied instead.
"""
import numpy as np
from mpi4py import MPI

from ..errors import SimulationError
from ..physics.hpm import NonPositiveExner, ParticleOffGrid
from ..smoothing import SmoothingFailed
from ..swarm import OutsideGrid

CFL_CAUSE = ("time step too large for the fastest (acoustic) mode — reduce -time_dt, raise "
             "-smoothing_alpha, or lower the column top")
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
        if self.midpoint:
            model.pi_star_prev = self.grid.global_vec()  # checkpointed with the model's Vecs
            self._P = self.grid.global_vec()
            self._P_local = self.grid.da.createLocalVec()

    def warm_up(self):
        """Load the compiled kernels of the step (so the first step's timing is a step's)."""

    def start(self, force=True):
        """Accelerations at t = 0 (the one force evaluation the first step reuses); with
        force=False only the kernels are loaded (a restart restores A instead)."""
        self.warm_up()
        if self.heating is not None:
            empty = np.zeros((0, self.grid.dim))
            self.heating.update(np.zeros(0), empty, np.zeros(0), 0.0, 0.5 * self.heating.T)
        if force:
            self.force(0, 0.0)
            if self.midpoint:
                self.model.pi_star.copy(self.model.pi_star_prev)  # P = π*^0 in the first step

    def state(self):
        """What the next step depends on besides the particles and the model's Vecs."""
        return dict(stale=bool(self.stale), opened=bool(self._opened),
                    migrated=int(self.migrated))

    def set_state(self, state):
        self.stale = bool(state["stale"])
        self._opened = bool(state["opened"])
        self.migrated = int(state["migrated"])

    def heat(self, h, t, n=0):
        """θ_k += h Q(X_k, t)/π*(X_k)  (3.7), π* from the last force evaluation."""
        bad = None
        with self.timers("heat"):
            pi_p = self.model.exner_at_particles()  # collective
            with self.particles.fields("X", "theta") as (X, th):
                k = self.heating.update(th, X, pi_p, h, t)
                if k >= 0:
                    bad = f"non-positive Exner function {pi_p[k]} at {X[k]} in the heating"
        self.stale = True
        self.agree(bad, n, t)

    def step(self, n, t, last=False, on_open=None):
        """Advance from step n (time t) to n + 1, heating split around the step.

        on_open (last step only): called with the state a run that goes on would have after
        this step (the closing and the next opening half applied as one H(Δt)); then θ is put
        back and the closing H(Δt/2) alone applied, exactly as without on_open."""
        if self.midpoint:  # the heating is inside advance (fused into the deposit)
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

    def midpoint_heat(self, t):
        """For the force evaluation that ends the step from t (midpoint splitting): the fused
        heating callable for model.accelerations, or None when Q(t + Δt/2) = 0.  Collective
        (ghost update of P); moves π*^n into pi_star_prev for the next step."""
        if not self.midpoint:
            return None
        model, tm = self.model, t + 0.5 * self.dt
        heat = None
        if self.heating.active(tm):
            P = self._P
            model.pi_star.copy(P)
            P.scale(1.5)
            P.axpy(-0.5, model.pi_star_prev)  # π* at t^{n+1/2}, O(Δt²)
            self.grid.to_local(P, self._P_local)
            Pl = self._P_local.getArray(readonly=True)
            geometry = self.grid.kernel_args()
            vmap, h, heating = self.vmap, self.dt, self.heating

            def heat(X, V, m, th, scale, out):
                return heating.heat_deposit(X, V, vmap, m, th, scale, Pl, h, tm, geometry, out)
        model.pi_star.copy(model.pi_star_prev)
        return heat

    def force(self, n, t, heat=None):
        """model.accelerations(heat) with every failure agreed on by all ranks."""
        bad, cause = None, CFL_CAUSE
        try:
            self.model.accelerations(heat)
        except NonPositiveExner as exc:
            bad = f"non-positive Exner function at {exc.where} in the heating"
        except (ParticleOffGrid, OutsideGrid) as exc:
            bad = f"particle {getattr(exc, 'where', '')} outside this rank's grid"
        except SmoothingFailed as exc:  # not RuntimeError: that would catch PETSc.Error too
            bad, cause = f"smoothing solve failed ({exc})", SOLVER_CAUSE
        self.agree(bad, n, t, cause)

    def agree(self, bad, n, t, cause=CFL_CAUSE):
        """Collective: if any rank saw a failure, every rank raises the same SimulationError."""
        flag = self.comm.allreduce(0 if bad is None else 1, op=MPI.SUM)
        if flag:
            msgs = [m for m in self.comm.allgather(None if bad is None else (bad, cause)) if m]
            raise SimulationError(n, t, msgs[0][0], msgs[0][1])
