"""Orchestration of an HPM run: set up grid, particles and model from a case, step, record.

Physics lives in physics/, kernels in kernels/, PETSc plumbing in grid.py and swarm.py; this
module only wires them together and owns the time loop and the output files.
"""
import json
import time

import numpy as np
from mpi4py import MPI

from .errors import CaseError, SimulationError
from .explicit_rk import needs_fields
from .grid import Grid
from .io.diagnostics import DiagnosticsFile
from .io.state import write_particles
from .petsc_env import petsc_version
from .physics import column as col
from .physics.heating import ConveyorBelt
from .physics.hpm import HPMModel
from .profiling import Timers, stage
from .swarm import OutsideGrid, Particles
from .io.fields import FieldWriter
from .timestepping import make_stepper, max_speed

SERIES = ("time", "step", "kinetic", "potential", "internal", "total", "max_speed",
          "particles", "mass")


class ColumnRun:
    """The hydrostatic column (§3.2.4) in the case's own dimension."""

    def __init__(self, case, comm, timers=None):
        self.case = case
        self.comm = comm
        self.mpi = comm.tompi4py()
        self.timers = timers or Timers()
        g = case.grid
        self.grid = Grid(comm, g.lower, g.upper, g.cells, g.periodic, g.order)
        self.particles = Particles(self.grid, needs_fields(case.integrator.name))
        self.model = HPMModel(self.grid, self.particles, case.physics, self.timers,
                              smoothing=case.smoothing)
        self._build()
        self.heating = ConveyorBelt(case.heating, self.grid) if case.heating.Q0 != 0.0 else None
        self.stepper = make_stepper(case.integrator.name, self.model, case.time.dt, self.timers,
                                    self.heating, case.heating.splitting)

    # -- initial state -----------------------------------------------------------------------
    def _build(self):
        """Balanced initial state of §3.2.4.  The deposit weights m_k θ_k = ρ0T0 µ⁰(Z_k) V_k do
        not depend on θ, so: deposit → π(0) → correction c → π* = Aπ(0) + c (= π⁰), and only
        then θ_k = −g/∂_Z π*(Z_k) and m_k = ρ0T0 µ⁰ V_k/θ_k — balance against the very field
        the force will use."""
        case, grid, model = self.case, self.grid, self.model
        g = case.physics.g
        X, volume = col.lattice(case, grid)
        self.n_massive = X.shape[0]
        self.z_range = (float(X[:, -1].min()), float(X[:, -1].max()))
        pi0 = col.pi0_field(case, grid)
        self.pi0 = pi0
        # every rank generated the same global arrays; keep the particles this rank owns
        mine = self.particles.owners(X) == self.particles.rank
        Xm = X[mine]
        q = col.deposit_weights(case, model, Xm, volume)          # m_k θ_k
        gid = np.nonzero(mine)[0].astype(float)
        self.particles.add(Xm, np.zeros_like(Xm), q, np.ones(len(q)), gid)
        model.deposit_density()
        model.exner()
        field = pi0
        if case.column.balance_correction:
            model.set_balance_correction(pi0)
            field = model.effective_exner()
        elif model.smoother is not None:
            field = model.effective_exner()
        with self.particles.fields("X", "mass", "theta") as (Xl, m, th):
            th[:] = col.balanced_theta(model, field, Xl, g)
            m[:] = q / th
            ok = bool(np.all(np.isfinite(th) & (th > 0)))
            worst = float(Xl[np.argmin(np.where(np.isfinite(th), th, -np.inf)), -1]) \
                if not ok else 0.0
        if not self.mpi.allreduce(ok, op=MPI.LAND):
            z = self.mpi.allreduce(worst if not ok else -np.inf, op=MPI.MAX)
            raise CaseError(None, "column.z_end", f"no hydrostatic balance near z = {z:.4g} "
                            "(∂π*/∂z ≥ 0 next to the wall); end the column lower")
        self._add_probes(field)
        self.reference_energy = sum(model.energies())
        self._perturb()

    def _add_probes(self, field):
        """Massless test particles, θ from balance at the equilibrium height (computed by the
        rank that owns it), started displaced by dz."""
        P, dz = col.probe_positions(self.case, self.grid)
        self.n_probes = P.shape[0]
        if not self.n_probes:
            return
        eq_mine = self.particles.owners(P) == self.particles.rank
        theta_p = np.zeros(self.n_probes)
        theta_p[eq_mine] = col.balanced_theta(self.model, field, P[eq_mine], self.case.physics.g)
        theta_p = self.mpi.allreduce(theta_p)
        Pd = P.copy()
        Pd[:, -1] += dz
        pm = self.particles.owners(Pd) == self.particles.rank
        self.particles.add(Pd[pm], np.zeros_like(Pd[pm]), np.zeros(pm.sum()), theta_p[pm],
                           self.n_massive + np.nonzero(pm)[0].astype(float))
        self.probe_equilibrium = P[:, -1].copy()
        self.probe_theta = theta_p

    def _perturb(self):
        p = self.case.perturbation
        if p.kind == "none":
            return
        lo, hi = self.z_range
        with self.particles.fields("X", "V", "gid") as (X, V, gid):
            massive = gid < self.n_massive
            field = col.perturbation(self.case, X[massive], lo, hi, self.grid)
            if p.kind == "velocity":
                V[massive, -1] += field
            else:
                X[massive, -1] += field
        try:
            self.particles.migrate()
            if self.mpi.size == 1:
                with self.particles.fields("X") as X:
                    self.particles.owners(X)
        except OutsideGrid:
            raise CaseError(None, "perturbation.amplitude", "the displacement moves particles "
                            "off the grid; use a smaller amplitude") from None

    # -- diagnostics -------------------------------------------------------------------------
    def record(self, step, t):
        with self.timers("diagnostics"):
            if self.stepper._stale:  # θ changed by a heating substep since the last deposit
                self.model.deposit_density()
            kin, pot, internal = self.model.energies()
            with self.particles.fields("mass") as m:
                mass_local = float(np.sum(m))
            mass = self.mpi.allreduce(mass_local)
            return dict(time=t, step=step, kinetic=kin, potential=pot, internal=internal,
                        total=kin + pot + internal, max_speed=max_speed(self.particles, self.comm),
                        particles=self.particles.global_size, mass=mass)

    def exact_total_mass(self):
        """Σ m_k exactly rounded (math.fsum over all particles on rank 0): independent of the
        particle order and of the number of ranks, so conservation shows bit for bit."""
        import math
        with self.particles.fields("mass") as m:
            parts = self.mpi.gather(m.copy())
        total = math.fsum(np.concatenate(parts)) if self.mpi.rank == 0 else None
        return self.mpi.bcast(total)

    def probe_heights(self):
        """Heights of the probes ordered by probe index (collective)."""
        z = np.zeros(self.n_probes)
        with self.particles.fields("X", "gid") as (X, gid):
            sel = gid >= self.n_massive
            idx = (gid[sel] - self.n_massive).astype(int)
            z[idx] = X[sel, -1]
        return self.mpi.allreduce(z) if self.mpi.size > 1 else z

    def destroy(self):
        self.model.destroy()
        self.pi0.destroy()
        self.particles.destroy()
        self.grid.destroy()


def energy_scale(run, e0):
    """Scale of energy_rel_error_max: the perturbation's energy E(0) − E_balanced when the case
    is perturbed, else |E(0)| (a resting column)."""
    scale = abs(e0 - run.reference_energy)
    if run.case.perturbation.kind == "none" or scale == 0.0:
        scale = abs(e0)
    return scale


def run_column(case, outdir, comm, say=print, help_only=False):
    """Run a hydrostatic-column case; write outputs in outdir; return the summary dict."""
    timers = Timers()
    mpi = comm.tompi4py()
    t_start = time.perf_counter()
    with stage("setup"):
        run = ColumnRun(case, comm, timers)
        run.stepper.start()
    if help_only:
        run.destroy()
        return None
    dt, steps, every = case.time.dt, case.time.steps, case.output.every
    diag = DiagnosticsFile(outdir / "diagnostics.h5", SERIES, comm, probes=run.n_probes,
                           attrs=dict(case=case.problem, dt=dt, steps=steps))
    summary = dict(case=case.problem, ranks=mpi.size, steps=0, particles=run.particles.global_size,
                   massive_particles=run.n_massive, probes=run.n_probes, dim=run.grid.dim,
                   dt=dt, petsc_version=petsc_version(), status="running")
    fields = None
    if case.output.field_times:
        fields = FieldWriter(outdir / "fields.h5", run.grid, run.particles,
                             case.output.field_times, dt)
        fields.snapshot_theta0()
        fields.maybe_write(0.0)
    with timers("output"):
        write_particles(str(outdir / "particles_initial.h5"), run.particles, 0.0, 0)
    first = run.record(0, 0.0)
    mass0 = run.exact_total_mass()
    diag.append(first)
    e0, kmax = first["total"], first["kinetic"]
    scale = energy_scale(run, e0)
    err_max = 0.0
    probe_t, probe_z = [0.0], [run.probe_heights()] if run.n_probes else []
    last = first
    t = 0.0
    n = 0
    progress_every = max(steps // 10, 1)
    t_loop = time.perf_counter()
    try:
        with stage("timestepping"):
            for n in range(steps):
                run.stepper.step(n, t, last=(n + 1 == steps))
                t = (n + 1) * dt
                if fields is not None:
                    with timers("output"):
                        fields.maybe_write(t)
                if run.n_probes:
                    probe_t.append(t)
                    probe_z.append(run.probe_heights())
                if (n + 1) % every == 0 or n + 1 == steps:
                    last = run.record(n + 1, t)
                    if not np.isfinite(last["total"]):
                        raise SimulationError(n + 1, t, "non-finite energy",
                                              "time step too large (acoustic CFL)")
                    diag.append(last)
                    if run.n_probes:
                        diag.append_probes(probe_t, np.array(probe_z))
                        probe_t, probe_z = [], []
                    err_max = max(err_max, abs(last["total"] - e0))
                    kmax = max(kmax, last["kinetic"])
                if case.output.progress and (n + 1) % progress_every == 0 and \
                        time.perf_counter() - t_start > 5.0:
                    say(f"  step {n + 1}/{steps}  t = {t:.4g}  E_kin = {last['kinetic']:.4e}  "
                        f"{time.perf_counter() - t_start:.1f} s")
        summary["status"] = "ok"
        failure = None
    except SimulationError as exc:
        summary["status"] = "blow-up"
        summary["error"] = str(exc)
        failure = exc
    loop_time = time.perf_counter() - t_loop
    steps_done = n + 1 if failure is None else failure.step - 1
    with stage("output"), timers("output"):
        diag.set_attrs(status=summary["status"], steps_done=steps_done)
        diag.close()
        if fields is not None:
            fields.close()
        if failure is None:
            write_particles(str(outdir / "particles_final.h5"), run.particles, t, steps_done)
    summary.update(
        steps=steps_done, wall_time_s=time.perf_counter() - t_start,
        time_per_step_s=loop_time / max(steps_done, 1), stage_times_s=timers.report(),
        max_speed_final=last["max_speed"], kinetic_energy_final=last["kinetic"],
        kinetic_energy_max=kmax, energy_initial=e0, energy_balanced=run.reference_energy,
        energy_scale=scale, energy_rel_error_max=err_max / scale if scale else 0.0,
        particles_final=last["particles"], mass_initial=mass0, mass_final=run.exact_total_mass(),
        migrated_particles=run.stepper.migrated)
    if run.n_probes:
        summary["probes"] = probe_summary(run, outdir)
    if run.model.smoother is not None:
        summary["smoother_iterations_last"] = run.model.smoother.last_iterations
    if mpi.rank == 0:
        with open(outdir / "summary.json", "w") as fh:
            json.dump(summary, fh, indent=2)
        if case.output.plots:
            from .plot import make_plots
            try:
                make_plots(outdir)
            except Exception as exc:  # figures are a convenience: never lose the run for them
                say(f"hpm_petsc: warning: plotting failed ({exc.__class__.__name__}: {exc})")
    run.destroy()
    if failure is not None:
        raise failure
    return summary


def probe_summary(run, outdir):
    """Measured oscillation frequency of each probe next to the frozen-field prediction."""
    from .diagnostics import buoyancy
    out = []
    if run.mpi.rank == 0:
        from .io.diagnostics import read_diagnostics
        data = read_diagnostics(outdir / "diagnostics.h5")
        tp, zp = data["probes/time"], data["probes/z"]
    for i in range(run.n_probes):
        z0 = float(run.probe_equilibrium[i])
        pred = buoyancy.frozen_field_frequency(run, z0, float(run.probe_theta[i]))
        meas = buoyancy.measured_frequency(tp, zp[:, i] - z0) if run.mpi.rank == 0 else None
        meas = run.mpi.bcast(meas)
        out.append(dict(z0=z0, omega_measured=meas, omega_frozen_field=pred,
                        omega_analytic=float(np.sqrt(3.0 * run.case.physics.g / z0))))
    return out
