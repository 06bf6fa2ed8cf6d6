"""The engine: one HPM run of any scene — grid, particles, model, stepper, time loop, output.

Physics lives in physics/, kernels in kernels/, PETSc plumbing in grid.py and swarm.py, the
experiments in scenes/ (looked up by the case's `problem`; none is named here).  This module
wires them together and owns the time loop and the output files, checkpoints and restarts
(io/checkpoint.py), SIGTERM/SIGINT (interrupt.py: finish the step, checkpoint, exit status 4)
and progress (progress.py).
"""
import json
import os
import pathlib
import signal
import time

import numpy as np

from .diagnostics.balance import GeostrophicBalance, HydrostaticBalance
from .diagnostics.buoyancy import Probes
from .diagnostics.core import Energy, Mass, MaxSpeed
from .errors import Interrupted, SimulationError
from .grid import Grid
from .initialisation.geostrophic import add_background_wind
from .initialisation.hydrostatic import Background, layer_weights, perturb
from .interrupt import StopRequests
from .io.checkpoint import NAME as CHECKPOINT, continue_series, write_checkpoint
from .io.diagnostics import DiagnosticsFile
from .io.fields import FieldWriter
from .io.state import write_particles
from .parallel import exact_sum
from .petsc_env import petsc_version
from .physics.acoustic import acoustic_limit
from .physics.heating import ConveyorBelt
from .physics.hpm import HPMModel
from .profiling import Timers, stage
from .progress import Progress
from .scenes import scene_for
from .stepping import extra_fields, extra_scalar_fields, make_rotation, make_stepper
from .swarm import Particles


class Run:
    """Everything one run holds: case, scene, grid, particles, model, stepper, diagnostics."""

    def __init__(self, case, comm, timers=None):
        self.case = case
        self.comm = comm
        self.mpi = comm.tompi4py()
        self.timers = timers or Timers()
        self.time, self.failed = 0.0, False  # set by run_case at the end (scene summaries)
        self.scene = scene_for(case)(case)
        g = case.grid
        self.grid = Grid(comm, g.lower, g.upper, g.cells, g.periodic, g.order,
                         layer_weights(case) if g.balance else None)
        self.particles = Particles(self.grid, case.velocity_dim,
                                   extra_fields(case.integrator.name), extra_scalar_fields(case))
        self.model = HPMModel(self.grid, self.particles, case.physics, self.timers,
                              smoothing=case.smoothing)
        self.rotation = make_rotation(case, self.grid)
        self.background = Background(self, self.scene.pi0)
        add_background_wind(self, *case.thermal_wind())
        self.scene.set_velocities(self)
        self.reference_energy = sum(self.model.energies())
        perturb(self)
        self.scene.perturb(self)
        if case.background.dbdy != 0.0:  # θ_k(0) of θ_k = θ_k(0)(1 − (∂b/∂y) y_k/g)
            with self.particles.fields("theta", "theta_init") as (th, th0):
                th0[...] = th
        self.heating = ConveyorBelt(case.heating, self.grid) if case.heating.Q0 != 0.0 else None
        self.stepper = make_stepper(case, self.model, self.timers, self.heating, self.rotation)
        self.diagnostics = [Energy(), MaxSpeed(), Mass(), HydrostaticBalance()]
        if self.rotation is not None:
            self.diagnostics.append(GeostrophicBalance())
        self.diagnostics += self.scene.diagnostics(self)
        self.probes = Probes(self) if self.background.n_probes else None
        for d in self.diagnostics:
            d.setup(self)

    @property
    def n_massive(self):
        return self.background.n_massive

    @property
    def series_names(self):
        names = ["time", "step"]
        for d in self.diagnostics:
            names += list(d.names)
        return names

    def record(self, step, t):
        """One row of every diagnostic (collective)."""
        with self.timers("diagnostics"):
            self.stepper.refresh(step, t)
            row = dict(time=t, step=step)
            for d in self.diagnostics:
                row.update(d.compute(self))
            return row

    def exact_total_mass(self):
        """Σ m_k exactly rounded over all ranks (independent of order and rank count)."""
        with self.particles.fields("mass") as m:
            return exact_sum(m, self.mpi)

    def destroy(self):
        self.model.destroy()
        self.background.destroy()
        self.particles.destroy()
        self.grid.destroy()


def peak_memory_mb():
    """This process's peak resident memory (MB)."""
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def energy_scale(run, e0):
    """Scale of energy_rel_error_max: the perturbation's energy E(0) − E_balanced when the case
    is perturbed, else |E(0)| (a resting state)."""
    scale = abs(e0 - run.reference_energy)
    if run.case.perturbation.kind == "none" or scale == 0.0:
        scale = abs(e0)
    return scale


def _keep_earlier_fields(outdir, step, mpi):
    """A resumed run writes a new fields.h5 (the times after its checkpoint): keep the one the
    run before it wrote as fields_before_step<N>.h5."""
    if mpi.rank == 0:
        old = outdir / "fields.h5"
        if old.exists():
            os.replace(old, outdir / f"fields_before_step{step}.h5")
    mpi.Barrier()


def run_case(case, outdir, comm, say=print, help_only=False, restart=None, after_setup=None):
    """Run an HPM case (any scene); write outputs in outdir; return the summary dict.

    restart: an io.checkpoint.Checkpoint (open_checkpoint, validated against the case) to
    continue from.  checkpoint.h5 is written every output.checkpoint_every steps and when
    SIGTERM/SIGINT/SIGUSR1 stops the run (then Interrupted is raised after the output is
    written)."""
    timers = Timers()
    mpi = comm.tompi4py()
    t_start = time.perf_counter()
    # rank 0 looks and tells the others (as the CLI's mkdir does): all raise together, none is
    # left in a collective, whatever each rank's view of a shared file system
    if not help_only and not mpi.bcast(pathlib.Path(outdir).is_dir() if mpi.rank == 0 else None):
        raise FileNotFoundError(f"output directory {outdir} does not exist (run_case writes "
                                "into an existing one; the command line creates it)")
    dt_max, cs = acoustic_limit(case)
    if case.time.dt > dt_max:
        say(f"hpm_petsc: warning: time.dt = {case.time.dt:g} exceeds the predicted acoustic "
            f"limit {dt_max:.4g} (c_s = {cs:.4g}, smoothing.alpha = {case.smoothing.alpha:g}; "
            "physics/acoustic.py): expect a blow-up")
    with stage("setup"):
        run = Run(case, comm, timers)
        run.stepper.start(force=restart is None)  # a restart restores the accelerations
        if after_setup is not None:  # e.g. the unknown-option check, before anything is written
            after_setup()
    if help_only:
        run.destroy()
        return None
    dt, steps, every = case.time.dt, case.time.steps, case.output.every
    ck_every, ck_path = case.output.checkpoint_every, outdir / CHECKPOINT
    probes = run.probes
    probe_names = Probes.per_step if probes else ()
    probe_every = getattr(case.output, "probes_every", 1)
    diag = DiagnosticsFile(outdir / "diagnostics.h5", run.series_names, comm,
                           probes=probes.n if probes else 0,
                           probe_names=Probes.per_step,
                           attrs=dict(case=case.problem, dt=dt, steps=steps))
    summary = dict(case=case.problem, ranks=mpi.size, steps=0, particles=run.particles.global_size,
                   massive_particles=run.n_massive, probes=probes.n if probes else 0,
                   dim=run.grid.dim, velocity_components=run.particles.vdim,
                   cells=[int(c) for c in run.grid.cells], dt=dt,
                   rotation=dict(f0=case.rotation.f0, beta=case.rotation.beta),
                   petsc_version=petsc_version(), status="running")
    fields = None
    if case.output.field_times:
        if restart is not None:
            _keep_earlier_fields(outdir, restart.step, mpi)
        fields = FieldWriter(outdir / "fields.h5", run.grid, run.particles,
                             case.output.field_times, dt)
        fields.snapshot_theta0()  # θ(0) of the initial state (a restart builds it too)
        if restart is None:
            fields.maybe_write(0.0)
    # every step, all of the run (rows past `written` go to diagnostics.h5 at the next record)
    probe_series = {k: [] for k in ("time",) + probe_names}
    if restart is None:
        with timers("output"):
            write_particles(str(outdir / "particles_initial.h5"), run.particles, 0.0, 0)
        first = run.record(0, 0.0)
        mass0 = run.exact_total_mass()
        diag.append(first)
        rows = [first]
        e0 = first["total"]
        scale = energy_scale(run, e0)
        probe_series["time"].append(0.0)
        if probes:
            for k, v in probes.row(run, 0.0).items():
                probe_series[k].append(v)
        n0 = 0
    else:
        with stage("setup"):
            restart.restore(run)
        run.reference_energy = float(restart["energy_balanced"])
        e0, scale = float(restart["energy_initial"]), float(restart["energy_scale"])
        mass0 = float(restart["mass_initial"])
        rows = []
        if continue_series(diag, run.series_names, restart.series, restart.probe_series,
                           probe_names):
            old = restart.series
            rows = [{k: float(old[k][i]) for k in run.series_names}
                    for i in range(len(old["time"]))]
            if probes:
                probe_series = {k: list(restart.probe_series[k]) for k in probe_series}
        else:
            why = restart.warning or (f"diagnostics.h5 next to the checkpoint has other series: "
                                      f"the resumed diagnostics.h5 starts at step {restart.step}")
            say(f"hpm_petsc: warning: {why}")
        n0 = restart.step
        summary["restart"] = dict(checkpoint=restart.path, step=n0, ranks_written=restart.ranks)
    written = len(probe_series["time"]) if restart is not None else 0
    last_checkpoint = None

    def flush_probes():
        nonlocal written
        if probes and len(probe_series["time"]) > written:
            diag.append_probes(probe_series["time"][written:],
                               {k: np.array(probe_series[k][written:]) for k in probe_names})
            written = len(probe_series["time"])

    def record(step, t):
        row = run.record(step, t)
        if not np.isfinite(row["total"]):
            raise SimulationError(step, t, "non-finite energy",
                                  "time step too large (acoustic CFL)")
        diag.append(row)
        rows.append(row)
        flush_probes()

    def after_step(n):
        """What follows step n → n + 1: fields, probe rows, a record when due.  True if
        recorded."""
        t = (n + 1) * dt
        if fields is not None:
            with timers("output"):
                fields.maybe_write(t)
        if probes and (n + 1) % probe_every == 0:
            probe_series["time"].append(t)
            for k, v in probes.row(run, t).items():
                probe_series[k].append(v)
        if (n + 1) % every == 0 or n + 1 == steps:
            record(n + 1, t)
            return True
        return False

    def checkpoint(step, replay=False):
        nonlocal last_checkpoint
        flush_probes()
        with timers("output"):
            write_checkpoint(ck_path, run, dict(
                step=step, time=step * dt, energy_initial=e0,
                energy_balanced=run.reference_energy, energy_scale=scale, mass_initial=mass0,
                diagnostics_rows=len(rows), probe_rows=written, replay=replay))
        last_checkpoint = step

    t = n0 * dt
    n = n0 - 1
    interrupted = None
    stop = StopRequests(mpi)
    progress = Progress(case.output.progress, mpi.rank, steps, n0, say, t_start)
    t_loop = time.perf_counter()
    before_loop = timers.snapshot()
    failure = None
    with stop:  # the handlers stay until the output is written
        try:
            with stage("timestepping"):
                if restart is not None and restart.replay:  # checkpoint taken inside step n0
                    after_step(n0 - 1)
                for n in range(n0, steps):
                    last = n + 1 == steps
                    due = ck_every > 0 and (n + 1) % ck_every == 0
                    # at the last step, the checkpoint holds the state of a run that goes on
                    on_open = (lambda s=n + 1: checkpoint(s, replay=True)) if due and last \
                        else None
                    run.stepper.step(n, t, last=last, on_open=on_open)
                    t = (n + 1) * dt
                    recorded = after_step(n)
                    if due and not last:
                        checkpoint(n + 1)
                    signum = stop.agreed()
                    if signum and not last:
                        if not due:
                            checkpoint(n + 1)
                        run.stepper.close(n + 1, t)  # the final output at t, after the checkpoint
                        if not recorded:
                            record(n + 1, t)
                        interrupted = signal.Signals(signum).name
                        break
                    progress.update(n + 1, t, rows)
            summary["status"] = "interrupted" if interrupted else "ok"
        except SimulationError as exc:
            summary["status"] = "blow-up"
            summary["error"] = str(exc)
            failure = exc
        loop_time = time.perf_counter() - t_loop
        loop_stages = timers.report(since=before_loop)
        steps_done = n + 1 if failure is None else failure.step - 1
        progress.finish(steps_done, steps_done * dt)
        with stage("output"), timers("output"):
            diag.set_attrs(status=summary["status"], steps_done=steps_done)
            diag.close()
            if fields is not None:
                fields.close()
            if failure is None:
                write_particles(str(outdir / "particles_final.h5"), run.particles, t, steps_done)
        series = {k: np.array([r[k] for r in rows]) for k in run.series_names}
        err_max = float(np.max(np.abs(series["total"] - e0))) if rows else 0.0
        summary.update(
            steps=steps_done, wall_time_s=time.perf_counter() - t_start,
            time_per_step_s=loop_time / max(steps_done - n0, 1), stage_times_s=timers.report(),
            loop_stage_times_s=loop_stages,
            energy_initial=e0, energy_balanced=run.reference_energy,
            energy_scale=scale, energy_rel_error_max=err_max / scale if scale else 0.0,
            particles_final=run.particles.global_size, mass_initial=mass0,
            mass_final=run.exact_total_mass(), migrated_particles=run.stepper.migrated)
        U, shear, _ = case.thermal_wind()
        if case.rotation.on and (U or shear):  # f U(z) in v acts on the particles' v
            summary["energy_note"] = ("the background wind's geostrophic force f U(z) does "
                                      "work on v: the energy is not conserved")
        if last_checkpoint is not None:
            summary["checkpoint"] = dict(path=str(ck_path), step=last_checkpoint)
        if interrupted:
            summary["interrupted"] = dict(signal=interrupted, step=steps_done,
                                          checkpoint=str(ck_path))
        run.time, run.failed = t, failure is not None  # for the scene's summary
        if rows:
            for d in run.diagnostics:
                summary.update(d.summary(run, series))
            summary.update(run.scene.summarize(run, series))
        if probes:
            summary["probes"] = probes.summary(run, {k: np.array(v)
                                                     for k, v in probe_series.items()})
        if run.model.smoother is not None:
            summary["smoother_iterations_last"] = run.model.smoother.last_iterations
            summary["smoother_solver"] = run.model.smoother.solver
        if run.heating is not None:
            summary["heating_splitting"] = getattr(run.stepper, "splitting", None)
            summary["heating_rate"] = "exner" if run.heating.by_exner else "theta"
        summary["peak_memory_mb_per_rank"] = mpi.allgather(peak_memory_mb())
        if mpi.rank == 0:
            with open(outdir / "summary.json", "w") as fh:
                json.dump(summary, fh, indent=2)
            # figures are a convenience: none when interrupted (under mpiexec the ranks have
            # about a second after the signal), `python -m hpm_petsc.plot DIR` makes them
            if case.output.plots and not interrupted:
                from .plot import make_plots
                try:
                    make_plots(outdir)
                except Exception as exc:  # never lose the run for them
                    say(f"hpm_petsc: warning: plotting failed ({exc.__class__.__name__}: {exc})")
        run.destroy()
        if failure is not None or interrupted:
            mpi.Barrier()  # every rank has written its part before any rank exits non-zero
    if failure is not None:
        raise failure
    if interrupted:
        raise Interrupted(steps_done, steps, t, interrupted, ck_path)
    return summary
