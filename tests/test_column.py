"""The hydrostatic column of §3.2.4 (issue 2 acceptance 1–4).  In-process runs on
PETSc.COMM_WORLD: in the mpiexec passes of scripts/test the same assertions hold in parallel
(the COMM_WORLD-vs-COMM_SELF comparisons run only there)."""
import numpy as np
import pytest
from conftest import PETSc, load, parallel_only

from hpm_petsc.io.diagnostics import read_diagnostics
from hpm_petsc.io.state import read_particles
from hpm_petsc.run import run_case as run_column


def run(case, outdir, comm=None):
    return run_column(case, outdir, comm or PETSc.COMM_WORLD, say=lambda *a: None)


@pytest.mark.mpi_passes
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


Z0 = (1.0, 2.0, 3.0)


@pytest.fixture(scope="module")
def probe_run(shared_module_tmp):
    """One 3000-step run of the resting column with a massless probe at each z0 (massless:
    the probes do not feel each other, so one run serves the three)."""
    probes = ", ".join(f"{{z: {z0}, dz: 1.0e-4}}" for z0 in Z0)
    case = load("hydrostatic_column.yaml", time_steps=3000, output_every=100,
                probes=f"[{probes}]", output_progress="false")
    s = run(case, shared_module_tmp)
    return s, read_diagnostics(shared_module_tmp / "diagnostics.h5")


@pytest.mark.mpi_passes
@pytest.mark.parametrize("i", range(len(Z0)), ids=[f"z0={z}" for z in Z0])
def test_massless_probe_oscillates_at_buoyancy_frequency(probe_run, i):
    """Acceptance 2: a massless particle displaced by 1e-4 oscillates at the frozen-field
    frequency ω² = θ Σ_i π⁰_i ∂²ψ_i, ≈ 3g/z0 for this profile (within 1%)."""
    s, d = probe_run
    z0 = Z0[i]
    p = s["probes"][i]
    assert p["z0"] == z0
    assert p["omega_measured"] == pytest.approx(p["omega_frozen_field"], rel=1e-4)
    assert p["omega_measured"] == pytest.approx(np.sqrt(3.0 / z0), rel=0.01)
    # the massive column did not move: the probe is massless
    assert s["max_speed_final"] <= 1e-9
    dz = d["probes/z"][:, i] - z0
    assert d["probes/time"].shape[0] == 3001
    assert np.max(np.abs(dz)) == pytest.approx(1e-4, rel=1e-3)  # amplitude conserved


def energy_error(shared_tmp, dt, t_end, **kw):
    case = load("hydrostatic_column_perturbed.yaml", time_dt=dt,
                time_steps=int(round(t_end / dt)), output_every=max(int(round(0.5 / dt)), 1),
                probes="[]", output_progress="false", **kw)
    s = run(case, shared_tmp)
    d = read_diagnostics(shared_tmp / "diagnostics.h5")
    return s, d["time"], (d["total"] - d["total"][0]) / s["energy_scale"]


@pytest.mark.mpi_passes
def test_modified_energy_second_order_no_drift(shared_tmp):
    """Acceptance 3: with all particles perturbed, Störmer–Verlet conserves the modified energy
    with no drift over 10⁴ steps; the error (relative to the perturbation's energy) falls
    3.5–4.5× when Δt halves.  The Δt/2 run covers the first quarter (t ≤ 25) and is compared
    with the Δt run over the same window: the O(Δt²) error envelope is set within the first
    oscillations (its maximum is reached by t ≈ 5) and the 10⁴-step run shows it does not grow;
    measured ratio 4.049 over t ≤ 25 and 4.066 over the whole t ≤ 100.  The energy is recorded
    every 0.5 (a record costs ~10 steps of this 1D run): ratio 4.019, halves 1.012, slope
    −0.001 of the maximum, against 4.049, 1.004, −0.003 recorded every 0.1."""
    s1, t1, e1 = energy_error(shared_tmp, 0.01, 100.0)
    assert s1["steps"] == 10000
    # the perturbation energy is the scale, and is small compared to the column's energy
    assert 0 < s1["energy_scale"] < 1e-4 * abs(s1["energy_initial"])
    half = len(e1) // 2
    first, second = np.abs(e1[:half]).max(), np.abs(e1[half:]).max()
    assert second < 1.5 * first, "energy error grows: drift"
    slope = np.polyfit(t1, e1, 1)[0] * t1[-1]
    assert abs(slope) < 0.2 * np.abs(e1).max()
    assert s1["energy_rel_error_max"] == pytest.approx(np.abs(e1).max(), rel=1e-12)
    window = 25.0
    s2, t2, e2 = energy_error(shared_tmp, 0.005, window)
    ratio = np.abs(e1[t1 <= window + 1e-9]).max() / np.abs(e2).max()
    assert 3.5 <= ratio <= 4.5, ratio


def parallel_vs_serial(shared_tmp, name, **kw):
    """Run the perturbed column on COMM_WORLD (2 or 3 ranks) and on COMM_SELF."""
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


def agree(a, b):
    """Trajectories agree: positions to 1e-10 absolutely (X ≈ 0.5–2.5), velocities to 1e-9
    relative to max |V| (≈ 4e-3; the acceptance's absolute 1e-10 is 2.6e-8 relative).  Not
    1e-10 relative: the rank-count differences are round-off of the force, whose terms are
    O(g) while the net is O(|V|/t) — an absolute ≈ 6–9e-13 in V after 1000 steps, whatever |V|
    (measured relative 2.2e-10 at 2 ranks, 1.6e-10 at 3; 2.5e-11 for the big perturbation)."""
    assert np.abs(a["X"] - b["X"]).max() < 1e-10
    assert np.abs(a["V"] - b["V"]).max() <= 1e-9 * np.abs(b["V"]).max()


@parallel_only
def test_parallel_run_matches_serial_run_in_process(shared_tmp):
    """Acceptance 4: on COMM_WORLD (2 or 3 ranks) and on COMM_SELF the trajectories of the
    perturbed column (its case file) agree to 1e-10 after 1000 steps; particle count and
    total mass exactly conserved."""
    sp, a, b = parallel_vs_serial(shared_tmp, "case", time_steps=1000)
    agree(a, b)


@parallel_only
def test_migrations_conserve_particles_exactly(shared_tmp):
    """A 5× larger perturbation moves particles across rank boundaries: every migration keeps
    the count and each particle's mass exactly; trajectories still agree to 1e-10."""
    sp, a, b = parallel_vs_serial(shared_tmp, "big", time_steps=300, perturbation_amplitude=0.05)
    agree(a, b)
    assert sp["migrated_particles"] > 0


def test_smoothing_lowers_the_resting_columns_round_off_noise(shared_tmp):
    """The resting column's noise is round-off: its θ_k balance each particle exactly at its
    stored X_k (residual ~1e-12), until the drift moves one X_k by an ulp (4e-16 at z ≈ 2);
    that displacement against the grid-scale acoustic stiffness (ω_max² ≈ 2.3e6 on 512 cells,
    ∝ 1/Δz²) is an acceleration of ~1e-9, and the round-off of every later drift adds to it.
    The smoothing (3.11) divides the grid-scale stiffness by (1 + α²k²)² and the noise with it
    (measured on 512 cells at t = 0.5 … 1: median 1.3e-8 without, 4.7e-11 with α = 2Δz; 256
    cells 2.5e-9 and 9e-12; 1024 cells 1.4e-7 at t ≈ 1; docs/column.md, scripts/study_column_noise.py)."""
    res = {}
    for label, kw in (("raw", {}), ("smoothed", dict(smoothing_alpha=2 * 3.0 / 512,
                                                      smoothing_solver="fft"))):
        case = load("hydrostatic_column.yaml", grid_cells="[512]", time_dt=0.00125,
                    time_steps=800, output_every=80, output_progress="false", **kw)
        assert run(case, shared_tmp)["status"] == "ok"
        r = read_diagnostics(shared_tmp / "diagnostics.h5")["hydrostatic_residual_max"]
        res[label] = (r[0], float(np.median(r[5:])))
    assert res["raw"][0] <= 1e-11 and res["smoothed"][0] <= 1e-11  # balanced at t = 0
    assert res["raw"][1] >= 1e-9                                    # the ulp × stiffness noise
    assert res["raw"][1] >= 30.0 * res["smoothed"][1]
