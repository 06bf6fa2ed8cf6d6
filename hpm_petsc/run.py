"""The engine: one HPM run of any scene — grid, particles, model, stepper, time loop, output.

Physics lives in physics/, kernels in kernels/, PETSc plumbing in grid.py and swarm.py, the
experiments in scenes/ (looked up by the case's `problem`; none is named here).  This module
wires them together and owns the time loop and the output files.
"""
import json
import time

import numpy as np

from .diagnostics.balance import GeostrophicBalance, HydrostaticBalance
from .diagnostics.buoyancy import Probes
from .diagnostics.core import Energy, Mass, MaxSpeed
from .errors import SimulationError
from .grid import Grid
from .initialisation.hydrostatic import Background, perturb
from .io.diagnostics import DiagnosticsFile
from .io.fields import FieldWriter
from .io.state import write_particles
from .parallel import exact_sum
from .petsc_env import petsc_version
from .physics.heating import ConveyorBelt
from .physics.hpm import HPMModel
from .profiling import Timers, stage
from .scenes import scene_for
from .stepping import extra_fields, make_rotation, make_stepper
from .swarm import Particles


class Run:
    """Everything one run holds: case, scene, grid, particles, model, stepper, diagnostics."""

    def __init__(self, case, comm, timers=None):
        self.case = case
        self.comm = comm
        self.mpi = comm.tompi4py()
        self.timers = timers or Timers()
        self.scene = scene_for(case)(case)
        g = case.grid
        self.grid = Grid(comm, g.lower, g.upper, g.cells, g.periodic, g.order)
        self.particles = Particles(self.grid, case.velocity_dim,
                                   extra_fields(case.integrator.name))
        self.model = HPMModel(self.grid, self.particles, case.physics, self.timers,
                              smoothing=case.smoothing)
        self.rotation = make_rotation(case, self.grid)
        self.background = Background(self, self.scene.pi0)
        self.scene.set_velocities(self)
        self.reference_energy = sum(self.model.energies())
        perturb(self)
        self.scene.perturb(self)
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


def run_case(case, outdir, comm, say=print, help_only=False):
    """Run an HPM case (any scene); write outputs in outdir; return the summary dict."""
    timers = Timers()
    mpi = comm.tompi4py()
    t_start = time.perf_counter()
    with stage("setup"):
        run = Run(case, comm, timers)
        run.stepper.start()
    if help_only:
        run.destroy()
        return None
    dt, steps, every = case.time.dt, case.time.steps, case.output.every
    probes = run.probes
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
        fields = FieldWriter(outdir / "fields.h5", run.grid, run.particles,
                             case.output.field_times, dt)
        fields.snapshot_theta0()
        fields.maybe_write(0.0)
    with timers("output"):
        write_particles(str(outdir / "particles_initial.h5"), run.particles, 0.0, 0)
    first = run.record(0, 0.0)
    mass0 = run.exact_total_mass()
    diag.append(first)
    rows = [first]
    e0 = first["total"]
    scale = energy_scale(run, e0)
    probe_series = {"time": [0.0]}  # every step, all of the run (rows past `written` go to
    written = 0                      # diagnostics.h5 at the next record)
    if probes:
        probe_series.update({k: [v] for k, v in probes.row(run).items()})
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
                if probes:
                    probe_series["time"].append(t)
                    for k, v in probes.row(run).items():
                        probe_series[k].append(v)
                if (n + 1) % every == 0 or n + 1 == steps:
                    row = run.record(n + 1, t)
                    if not np.isfinite(row["total"]):
                        raise SimulationError(n + 1, t, "non-finite energy",
                                              "time step too large (acoustic CFL)")
                    diag.append(row)
                    rows.append(row)
                    if probes:
                        diag.append_probes(probe_series["time"][written:],
                                           {k: np.array(probe_series[k][written:])
                                            for k in Probes.per_step})
                        written = len(probe_series["time"])
                if case.output.progress and (n + 1) % progress_every == 0 and \
                        time.perf_counter() - t_start > 5.0:
                    say(f"  step {n + 1}/{steps}  t = {t:.4g}  E_kin = {rows[-1]['kinetic']:.4e}  "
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
    series = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    err_max = float(np.max(np.abs(series["total"] - e0)))
    summary.update(
        steps=steps_done, wall_time_s=time.perf_counter() - t_start,
        time_per_step_s=loop_time / max(steps_done, 1), stage_times_s=timers.report(),
        energy_initial=e0, energy_balanced=run.reference_energy,
        energy_scale=scale, energy_rel_error_max=err_max / scale if scale else 0.0,
        particles_final=int(rows[-1]["particles"]), mass_initial=mass0,
        mass_final=run.exact_total_mass(), migrated_particles=run.stepper.migrated)
    for d in run.diagnostics:
        summary.update(d.summary(run, series))
    summary.update(run.scene.summarize(run, series))
    if probes:
        summary["probes"] = probes.summary(run, {k: np.array(v) for k, v in probe_series.items()})
    if run.model.smoother is not None:
        summary["smoother_iterations_last"] = run.model.smoother.last_iterations
    summary["peak_memory_mb_per_rank"] = mpi.allgather(peak_memory_mb())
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
