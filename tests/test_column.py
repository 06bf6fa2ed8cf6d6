"""The hydrostatic column of §3.2.4 (issue 2 acceptance 1–4).  In-process runs on
PETSc.COMM_WORLD: in the mpiexec passes of scripts/test the same assertions hold in parallel."""
import numpy as np
import pytest
from conftest import PETSc, load

from hpm_petsc.io.diagnostics import read_diagnostics
from hpm_petsc.io.state import read_particles
from hpm_petsc.run import run_case as run_column


def run(case, outdir, comm=None):
    return run_column(case, outdir, comm or PETSc.COMM_WORLD, say=lambda *a: None)


def test_column_stays_at_rest(shared_tmp):
    """Acceptance 1: max |w| ≤ 1e-9 after 10⁴ steps of Δt = 0.01 (round-off only)."""
    case = load("hydrostatic_column.yaml", time_steps=10000, time_dt=0.01, output_every=1000,
                output_progress="false")
    s = run(case, shared_tmp)
    assert s["status"] == "ok" and s["steps"] == 10000
    assert s["max_speed_final"] <= 1e-9
    d = read_diagnostics(shared_tmp / "diagnostics.h5")
    assert np.max(d["max_speed"]) <= 1e-9
    # without the balance correction the O(Δz²) imbalance sets the column in motion
    case = load("hydrostatic_column.yaml", time_steps=300, column_balance_correction="false",
                output_progress="false")
    s = run(case, shared_tmp)
    assert s["max_speed_final"] > 1e-5


@pytest.mark.parametrize("z0", [1.0, 2.0, 3.0])
def test_massless_probe_oscillates_at_buoyancy_frequency(shared_tmp, z0):
    """Acceptance 2: a massless particle displaced by 1e-4 oscillates at the frozen-field
    frequency ω² = θ Σ_i π⁰_i ∂²ψ_i, ≈ 3g/z0 for this profile (within 1%)."""
    case = load("hydrostatic_column.yaml", time_steps=3000, output_every=100,
                probes=f"[{{z: {z0}, dz: 1.0e-4}}]", output_progress="false")
    s = run(case, shared_tmp)
    p = s["probes"][0]
    assert p["omega_measured"] == pytest.approx(p["omega_frozen_field"], rel=1e-4)
    assert p["omega_measured"] == pytest.approx(np.sqrt(3.0 / z0), rel=0.01)
    # the massive column did not move: the probe is massless
    assert s["max_speed_final"] <= 1e-9
    d = read_diagnostics(shared_tmp / "diagnostics.h5")
    dz = d["probes/z"][:, 0] - z0
    assert d["probes/time"].shape[0] == 3001
    assert np.max(np.abs(dz)) == pytest.approx(1e-4, rel=1e-3)  # amplitude conserved


def energy_error(shared_tmp, dt, t_end, **kw):
    case = load("hydrostatic_column_perturbed.yaml", time_dt=dt,
                time_steps=int(round(t_end / dt)), output_every=max(int(round(0.1 / dt)), 1),
                probes="[]", output_progress="false", **kw)
    s = run(case, shared_tmp)
    d = read_diagnostics(shared_tmp / "diagnostics.h5")
    return s, d["time"], (d["total"] - d["total"][0]) / s["energy_scale"]


def test_modified_energy_second_order_no_drift(shared_tmp):
    """Acceptance 3: with all particles perturbed, Störmer–Verlet conserves the modified energy
    with no drift over 10⁴ steps; the error (relative to the perturbation's energy) falls
    3.5–4.5× when Δt halves."""
    s1, t1, e1 = energy_error(shared_tmp, 0.01, 100.0)
    assert s1["steps"] == 10000
    # the perturbation energy is the scale, and is small compared to the column's energy
    assert 0 < s1["energy_scale"] < 1e-4 * abs(s1["energy_initial"])
    half = len(e1) // 2
    first, second = np.abs(e1[:half]).max(), np.abs(e1[half:]).max()
    assert second < 1.5 * first, "energy error grows: drift"
    slope = np.polyfit(t1, e1, 1)[0] * t1[-1]
    assert abs(slope) < 0.2 * np.abs(e1).max()
    s2, _, e2 = energy_error(shared_tmp, 0.005, 100.0)
    ratio = np.abs(e1).max() / np.abs(e2).max()
    assert 3.5 <= ratio <= 4.5
    assert s1["energy_rel_error_max"] == pytest.approx(np.abs(e1).max(), rel=1e-12)


def parallel_vs_serial(shared_tmp, name, **kw):
    """Run the perturbed column on COMM_WORLD (1, 2 or 3 ranks) and on COMM_SELF."""
    mpi = PETSc.COMM_WORLD.tompi4py()
    par = shared_tmp / f"par_{name}"
    ser = shared_tmp / f"ser_{name}{mpi.rank}"
    if mpi.rank == 0:
        par.mkdir()
    ser.mkdir()
    mpi.Barrier()
    kw = dict(probes="[]", output_progress="false", **kw)
    sp = run(load("hydrostatic_column_perturbed.yaml", **kw), par)
    ss = run(load("hydrostatic_column_perturbed.yaml", **kw), ser, PETSc.COMM_SELF)
    a = read_particles(par / "particles_final.h5")
    b = read_particles(ser / "particles_final.h5")
    start = read_particles(par / "particles_initial.h5")
    assert np.array_equal(a["gid"], b["gid"]) and np.array_equal(a["gid"], start["gid"])
    assert np.array_equal(a["mass"], b["mass"]) and np.array_equal(a["mass"], start["mass"])
    assert sp["particles_final"] == ss["particles_final"] == sp["particles"]
    assert sp["mass_final"] == sp["mass_initial"] == ss["mass_final"]  # exactly, any ranks
    return sp, a, b


def test_parallel_run_matches_serial_run_in_process(shared_tmp):
    """Acceptance 4: on COMM_WORLD (1, 2 or 3 ranks) and on COMM_SELF the trajectories of the
    perturbed column (its case file) agree to 1e-10 after 1000 steps; particle count and
    total mass exactly conserved."""
    sp, a, b = parallel_vs_serial(shared_tmp, "case", time_steps=1000)
    assert np.abs(a["X"] - b["X"]).max() < 1e-10
    assert np.abs(a["V"] - b["V"]).max() < 1e-10


def test_migrations_conserve_particles_exactly(shared_tmp):
    """A 5× larger perturbation moves particles across rank boundaries: every migration keeps
    the count and each particle's mass exactly; trajectories still agree to 1e-10."""
    sp, a, b = parallel_vs_serial(shared_tmp, "big", time_steps=300, perturbation_amplitude=0.05)
    assert np.abs(a["X"] - b["X"]).max() < 1e-10
    assert np.abs(a["V"] - b["V"]).max() < 1e-10
    if PETSc.COMM_WORLD.getSize() > 1:
        assert sp["migrated_particles"] > 0
