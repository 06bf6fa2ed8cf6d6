"""Rotation (issue 7): f-plane and β-plane Coriolis in 2.5D slices and 3D, the balance
diagnostics of §3.2.3, and the rotating scenes at small sizes.  In-process runs on
PETSc.COMM_WORLD: in the mpiexec passes of scripts/test the same assertions hold at 2 and 3
ranks (the COMM_WORLD-vs-COMM_SELF comparisons run only there)."""
import json

import numpy as np
import pytest
from conftest import PETSc, load, parallel_only

from hpm_petsc.io.diagnostics import read_diagnostics
from hpm_petsc.io.state import read_particles
from hpm_petsc.run import run_case

QUIET = dict(output_progress="false", output_plots="false")


def run(case, outdir, comm=None):
    return run_case(case, outdir, comm or PETSc.COMM_WORLD, say=lambda *a: None)


REST = {
    "2.5D f-plane": ("geostrophic_balance_small.yaml", dict(geostrophic_amplitude=0)),
    "3D f-plane": ("rotating_conveyor_belt_small.yaml", dict(heating_Q0=0)),
    "3D beta-plane": ("beta_plane_small.yaml", dict(anomaly_amplitude=0)),
}


@pytest.mark.parametrize("name", sorted(REST))
def test_rest_with_rotation_stays_at_rest(shared_tmp, name):
    """Acceptance 1: the resting balanced state with f ≠ 0: max speed ≤ 1e-9 after 3000 steps."""
    case_file, kw = REST[name]
    s = run(load(case_file, time_steps=3000, output_every=500, **kw, **QUIET), shared_tmp)
    assert s["status"] == "ok" and s["steps"] == 3000 and s["rotation"]["f0"] != 0
    d = read_diagnostics(shared_tmp / "diagnostics.h5")
    assert np.max(d["max_speed"]) <= 1e-9
    assert np.max(d["hydrostatic_residual_max"]) <= 1e-9


def test_geostrophic_steady_state(shared_tmp):
    """Acceptance 1: the balanced 2.5D slice (v = v_g of the discrete scheme) is a steady state:
    E_ag ≤ 1e-12 E_kin and the particles' accelerations at round-off over 3000 steps."""
    s = run(load("geostrophic_balance_small.yaml", time_steps=3000, output_every=100, **QUIET),
            shared_tmp)
    d = read_diagnostics(shared_tmp / "diagnostics.h5")
    assert d["kinetic"].min() > 1e-3  # a real flow: v_g ≈ 0.05–0.1
    assert np.max(d["ageostrophic_energy"] / d["kinetic"]) <= 1e-12
    assert np.max(d["balance_residual_rel"]) <= 1e-9
    a, b = read_particles(shared_tmp / "particles_initial.h5"), \
        read_particles(shared_tmp / "particles_final.h5")
    vmax = np.abs(a["V"]).max()
    # Δv over T = 30 bounds the mean acceleration: ≤ 1e-9 |v| / T
    assert np.abs(b["V"] - a["V"]).max() <= 1e-9 * vmax
    assert np.abs(b["X"] - a["X"]).max() <= 1e-9
    assert s["ageostrophic_energy_max"] <= 1e-12 * s["kinetic_energy_final"]


def test_balance_with_the_continuous_f_is_not_steady(shared_tmp):
    """The balance that Scovel's splitting holds is v = −a_x/f_eff, f_eff = (2/Δt)tan(fΔt/2):
    measured against the continuous v_g = −a_x/f the steady state shows the relative offset
    f/f_eff − 1 ≈ −(fΔt)²/12 in v (so an E_ag built with f would have a false floor)."""
    from hpm_petsc.run import Run
    case = load("geostrophic_balance_small.yaml", rotation_f0=5.0, time_dt=0.02, **QUIET)
    r = Run(case, PETSc.COMM_WORLD)
    try:
        with r.particles.fields("V", "A", "mass") as (V, A, m):
            sel = m > 0
            rel = V[sel, 1] / (-A[sel, 0] / 5.0) - 1.0
        f, h = 5.0, 0.02
        expected = f / (2 / h * np.tan(f * h / 2)) - 1.0
        assert expected == pytest.approx(-(f * h) ** 2 / 12, rel=0.02)
        if rel.size:
            assert np.allclose(rel, expected, rtol=1e-8, atol=0)
    finally:
        r.destroy()


@pytest.mark.parametrize("f,steps", [(2.0, 1600), (5.0, 650)])
def test_inertial_oscillation_turns_at_f(shared_tmp, f, steps):
    """Acceptance 2: the mean horizontal velocity of the 3D inertial oscillation turns at f
    (Scovel's exact gyration: predicted exactly f) within 1e-6 relative over ≥ 20 periods
    (20.4 and 20.7), E_kin constant to round-off.  Δt = 0.04, twice the case's: the gyration is
    exact for any Δt, so Δt does not enter (measured errors 4e-16 / 9e-16 in f, 2e-13 / 1e-14
    in E_kin at Δt = 0.04 and 7e-16 / 5e-16, 2e-13 / 1e-13 at 0.02)."""
    dt = 0.04
    periods = f * steps * dt / (2 * np.pi)
    assert periods >= 20
    s = run(load("inertial_oscillation_small.yaml", rotation_f0=f, time_steps=steps,
                 time_dt=dt, output_every=5, **QUIET), shared_tmp)
    assert s["inertial_frequency_expected"] == f
    assert s["inertial_frequency_rel_error"] <= 1e-6
    assert s["kinetic_energy_rel_variation"] <= 1e-10
    d = read_diagnostics(shared_tmp / "diagnostics.h5")
    speed = np.hypot(d["mean_u"], d["mean_v"])
    assert np.abs(speed / 0.05 - 1).max() <= 1e-10


def energy_errors(tmp, case_file, dt, t_end, **kw):
    case = load(case_file, time_dt=dt, time_steps=int(round(t_end / dt)),
                output_every=max(int(round(0.1 / dt)), 1), perturbation_kind="velocity",
                perturbation_amplitude=0.01, perturbation_kx=1, **kw, **QUIET)
    s = run(case, tmp)
    d = read_diagnostics(tmp / "diagnostics.h5")
    return (d["total"] - d["total"][0]) / s["energy_scale"], d["time"]


ENERGY = {
    "2.5D f-plane": ("geostrophic_balance_small.yaml", 0.01, {}),
    "3D f-plane": ("rotating_conveyor_belt_small.yaml", 0.02, dict(heating_Q0=0)),
    "3D beta-plane": ("beta_plane_small.yaml", 0.02, {}),
}


@pytest.mark.serial  # 3000 + 1500 steps per configuration: once is enough
@pytest.mark.parametrize("name", sorted(ENERGY))
def test_energy_with_rotation_second_order_no_drift(shared_tmp, name):
    """Acceptance 3: balanced state plus a smooth perturbation, rotation on: the modified
    energy has no drift over 3000 steps and its error falls 3.5–4.5× when Δt halves
    (Coriolis does no work).  The Δt/2 run covers the first quarter of the time and is
    compared with the Δt run over the same window: the error envelope is set within the first
    oscillations and the 3000-step run shows it does not grow (measured ratios over the
    quarter / the whole run: 4.040 / 4.040 2.5D, 4.029 / 4.060 3D f-plane, 4.069 / 4.042 3D
    β-plane).  The smoothing solve runs at rtol 1e-14: at the default 1e-10 the solve error
    (≈ rtol × E_internal ≈ 1e-6 here) is a floor above the O(Δt²) error of these small
    perturbations (measured ratios 2.0 and 1.3)."""
    case_file, dt, kw = ENERGY[name]
    kw = dict(kw, smoothing_rtol=1e-14)
    t_end = 3000 * dt
    e1, t1 = energy_errors(shared_tmp, case_file, dt, t_end, **kw)
    half = len(e1) // 2
    assert np.abs(e1[half:]).max() < 1.5 * np.abs(e1[:half]).max(), "energy error grows"
    slope = np.polyfit(t1, e1, 1)[0] * t1[-1]
    assert abs(slope) < 0.2 * np.abs(e1).max()
    window = t_end / 4
    first = np.abs(e1[t1 <= window + 1e-9]).max()
    e2, _ = energy_errors(shared_tmp, case_file, dt / 2, window, **kw)
    ratio = first / np.abs(e2).max()
    assert 3.5 <= ratio <= 4.5, ratio


def _parallel_vs_serial(tmp, case_file, **kw):
    mpi = PETSc.COMM_WORLD.tompi4py()
    par, ser = tmp / "par", tmp / f"ser{mpi.rank}"
    if mpi.rank == 0:
        par.mkdir()
    ser.mkdir()
    mpi.Barrier()
    sp = run(load(case_file, **kw, **QUIET), par)
    ss = run(load(case_file, **kw, **QUIET), ser, PETSc.COMM_SELF)
    a, b = read_particles(par / "particles_final.h5"), read_particles(ser / "particles_final.h5")
    start = read_particles(par / "particles_initial.h5")
    assert np.array_equal(a["gid"], b["gid"]) and np.array_equal(a["gid"], start["gid"])
    # masses: bitwise conserved within a run; across rank counts θ = −g/∂_Zπ* carries the
    # round-off of the parallel smoothing solve
    assert np.array_equal(a["mass"], start["mass"])
    assert np.abs(a["mass"] - b["mass"]).max() <= 1e-12 * np.abs(b["mass"]).max()
    assert sp["mass_final"] == sp["mass_initial"] and ss["mass_final"] == ss["mass_initial"]
    assert sp["particles_final"] == ss["particles_final"] == sp["particles"]
    for key in ("X", "V", "theta"):
        scale = np.abs(b[key]).max()
        assert np.abs(a[key] - b[key]).max() <= 1e-10 * scale, key
    return sp


@pytest.mark.parametrize("case_file,kw,migrates", [
    ("inertial_oscillation_small.yaml", dict(inertial_u0=0.5, inertial_v0=0.3, time_steps=200,
                                             perturbation_kind="velocity",
                                             perturbation_amplitude=0.2), True),
    ("beta_plane_small.yaml", dict(perturbation_kind="velocity", perturbation_amplitude=0.2,
                                   time_steps=200), True),
    ("geostrophic_balance_small.yaml", dict(geostrophic_u0=0.3, heating_Q0=5.0,
                                            heating_period=4.0, perturbation_kind="velocity",
                                            perturbation_amplitude=0.3, time_steps=200), False),
], ids=["3D f-plane", "3D beta-plane", "2.5D heated"])
@parallel_only
def test_ranks_agree_with_rotation(shared_tmp, case_file, kw, migrates):
    """Acceptance 4: COMM_WORLD (2, 3 ranks) and COMM_SELF agree to 1e-10 relative with
    particles migrating across ranks (3D; the 2.5D slice is split in z at 2–3 ranks and its
    particles stay on their rank); count and exact total mass conserved.  The smoothing
    solves run at rtol 1e-14: at the default 1e-10 the solver tolerance, not round-off,
    separates the runs (1e-8 in X after 200 steps, because serial ICC and parallel
    block-Jacobi ICC stop at different iterates)."""
    s = _parallel_vs_serial(shared_tmp, case_file, smoothing_rtol=1e-14, **kw)
    if PETSc.COMM_WORLD.getSize() > 1 and migrates:
        assert s["migrated_particles"] > 0


@pytest.mark.serial
def test_decomposition_in_two_directions_agrees(tmp_path):
    """Acceptance 4: the 3D f-plane run decomposed 2×2×1 (4 ranks, two horizontal
    directions) and 3×1×1 (3 ranks, split in x rather than the default z) agrees with one
    rank to 1e-10 relative while particles migrate; count, gids and exact mass conserved."""
    from conftest import CASES, run_cli
    opts = ["-inertial_u0", "0.5", "-inertial_v0", "0.3", "-perturbation_kind", "velocity",
            "-perturbation_amplitude", "0.2", "-time_steps", "200", "-smoothing_rtol", "1e-14",
            "-output_plots", "false", "-output_progress", "false"]
    case = CASES / "inertial_oscillation_small.yaml"
    (tmp_path / "n1").mkdir()  # one rank: in process, the same case through run_case
    run(load(case.name, inertial_u0=0.5, inertial_v0=0.3, perturbation_kind="velocity",
             perturbation_amplitude=0.2, time_steps=200, smoothing_rtol=1e-14, **QUIET),
        tmp_path / "n1", PETSc.COMM_SELF)
    a = read_particles(tmp_path / "n1" / "particles_final.h5")
    for n, procs in ((4, (2, 2, 1)), (3, (3, 1, 1))):
        out = tmp_path / f"n{n}"
        res = run_cli(case, *opts, "-output_dir", out, "-da_processors_x", procs[0],
                      "-da_processors_y", procs[1], "-da_processors_z", procs[2], np=n)
        assert res.returncode == 0, res.stderr
        b = read_particles(out / "particles_final.h5")
        s = json.loads((out / "summary.json").read_text())
        assert s["migrated_particles"] > 0 and s["mass_final"] == s["mass_initial"]
        assert np.array_equal(a["gid"], b["gid"])
        for key in ("X", "V", "theta"):
            assert np.abs(a[key] - b[key]).max() <= 1e-10 * np.abs(a[key]).max(), (n, key)
