"""The 2D vertical slice (issue 3) on the small conveyor belt (32×32, 14 976 particles):
rest, energy consistency of the smoothed force, serial/parallel agreement, heating, blow-up."""
import json

import numpy as np
import pytest
from conftest import CASES, PETSc, load, run_cli

from hpm_petsc.io.diagnostics import read_diagnostics
from hpm_petsc.io.fields import read_fields
from hpm_petsc.io.state import read_particles
from hpm_petsc.run import run_case as run_column

QUIET = dict(output_progress="false", output_plots="false", output_field_times="[]")


def run(case, outdir, comm=None):
    return run_column(case, outdir, comm or PETSc.COMM_WORLD, say=lambda *a: None)


def test_resting_slice_stays_at_rest(shared_tmp):
    """Acceptance 1: Q0 = 0, max speed ≤ 1e-9 after 3000 steps (with α = 0.3927 smoothing)."""
    s = run(load("conveyor_belt_small.yaml", heating_Q0=0, time_steps=3000, output_every=500,
                 **QUIET), shared_tmp)
    assert s["status"] == "ok" and s["steps"] == 3000
    assert s["max_speed_final"] <= 1e-9
    assert np.max(read_diagnostics(shared_tmp / "diagnostics.h5")["max_speed"]) <= 1e-9


def energy_error(shared_tmp, dt, consistent=True):
    case = load("conveyor_belt_small.yaml", heating_Q0=0, perturbation_kind="velocity",
                perturbation_amplitude=0.01, perturbation_kx=1, time_dt=dt,
                time_steps=int(round(30.0 / dt)), output_every=max(int(round(0.1 / dt)), 1),
                smoothing_consistent=str(consistent).lower(), **QUIET)
    s = run(case, shared_tmp)
    d = read_diagnostics(shared_tmp / "diagnostics.h5")
    return (d["total"] - d["total"][0]) / s["energy_scale"], d["time"]


@pytest.mark.serial  # three 3000–6000-step runs: once is enough
def test_smoothed_force_conserves_energy_at_second_order(shared_tmp):
    """Acceptance 2: heating off, smooth perturbation: no drift over 3000 steps, error falls
    3.5–4.5× when Δt halves; with the second smoothing left out it does not converge."""
    e1, t1 = energy_error(shared_tmp, 0.01)
    half = len(e1) // 2
    assert np.abs(e1[half:]).max() < 1.5 * np.abs(e1[:half]).max()
    e2, _ = energy_error(shared_tmp, 0.005)
    ratio = np.abs(e1).max() / np.abs(e2).max()
    assert 3.5 <= ratio <= 4.5
    bad, _ = energy_error(shared_tmp, 0.01, consistent=False)
    assert np.abs(bad).max() > 100 * np.abs(e1).max()


def test_small_conveyor_belt_parallel_matches_serial(shared_tmp):
    """Acceptance 6 (in process): COMM_WORLD (1–3 ranks) vs COMM_SELF agree to 1e-10 over 200
    steps with heating and smoothing; particle count and masses exactly conserved."""
    mpi = PETSc.COMM_WORLD.tompi4py()
    par, ser = shared_tmp / "par", shared_tmp / f"ser{mpi.rank}"
    if mpi.rank == 0:
        par.mkdir()
    ser.mkdir()
    mpi.Barrier()
    kw = dict(time_steps=200, heating_Q0=5.0, **QUIET)
    sp = run(load("conveyor_belt_small.yaml", **kw), par)
    ss = run(load("conveyor_belt_small.yaml", **kw), ser, PETSc.COMM_SELF)
    a, b = read_particles(par / "particles_final.h5"), read_particles(ser / "particles_final.h5")
    assert np.array_equal(a["gid"], b["gid"])
    for key in ("X", "V", "theta"):
        assert np.abs(a[key] - b[key]).max() < 1e-10
    assert np.array_equal(a["mass"], b["mass"])
    start = read_particles(par / "particles_initial.h5")
    assert np.array_equal(start["gid"], a["gid"]) and np.array_equal(start["mass"], a["mass"])
    assert sp["particles_final"] == ss["particles_final"] == sp["particles"]
    assert sp["kinetic_energy_final"] > 1e-8  # the heating did set the fluid in motion


@pytest.mark.serial
def test_cli_ranks_1_2_3_agree(tmp_path):
    """Acceptance 6: mpiexec -n 1/2/3 agree to 1e-10 over 200 steps of the small belt."""
    out = {}
    for n in (1, 2, 3):
        d = tmp_path / f"n{n}"
        res = run_cli(CASES / "conveyor_belt_small.yaml", "-time_steps", 200, "-output_dir", d,
                      "-output_plots", "false", np=n)
        assert res.returncode == 0, res.stderr
        out[n] = read_particles(d / "particles_final.h5")
        s = json.loads((d / "summary.json").read_text())
        assert s["mass_final"] == s["mass_initial"] and s["particles_final"] == s["particles"]
        start = read_particles(d / "particles_initial.h5")
        assert np.array_equal(start["gid"], out[n]["gid"])          # none lost or duplicated
        assert np.array_equal(start["mass"], out[n]["mass"])        # masses exactly conserved
    for n in (2, 3):
        for key in ("X", "V", "theta"):
            assert np.abs(out[n][key] - out[1][key]).max() < 1e-10
        assert np.array_equal(out[n]["mass"], out[1]["mass"])
        assert np.array_equal(out[n]["gid"], out[1]["gid"])


@pytest.mark.serial
def test_heating_drives_the_conveyor_belt(tmp_path):
    """The circulation of Fig. 3.1: rising over the heating, sinking over the cooling."""
    case = load("conveyor_belt_small.yaml", time_steps=1500, output_field_times="[15.0]",
                output_progress="false", output_plots="false")
    s = run(case, tmp_path)
    f = read_fields(tmp_path / "fields.h5")
    nx, nz = (int(n) for n in f["nodes"])
    w = f["w"][0].reshape(nz, nx)
    x = np.arange(nx) * 2 * np.pi / nx
    z = np.linspace(0, 2 * np.pi, nz)
    iz = np.argmin(np.abs(z - np.pi))
    hot, cold = np.argmin(np.abs(x - 1.5 * np.pi)), np.argmin(np.abs(x - 0.5 * np.pi))
    assert w[iz, hot] > 0 > w[iz, cold]
    assert w[iz, hot] > 0.5 * np.abs(w).max()
    assert s["kinetic_energy_max"] > 0


@pytest.mark.serial
def test_alpha_zero_blows_up_with_a_message(tmp_path):
    """Acceptance 4: α = 0 at Δt = 0.01 on the paper's grid is unstable (acoustic CFL; it
    blows up within ~40 steps): status ≠ 0, one line naming the step and the likely cause, the
    diagnostics so far intact, no NaN result reported as success."""
    out = tmp_path / "o"
    res = run_cli(CASES / "conveyor_belt.yaml", "-smoothing_alpha", "0", "-time_steps",
                  3000, "-output_dir", out, "-output_plots", "false", "-output_field_times",
                  "[]")
    assert res.returncode == 3
    line = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(line) == 1 and "blow-up at step" in line[0] and "smoothing_alpha" in line[0]
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "blow-up"
    d = read_diagnostics(out / "diagnostics.h5")
    assert np.all(np.isfinite(d["total"])) and len(d["time"]) >= 1


@pytest.mark.serial
def test_slower_activation_returns_closer_to_balance(tmp_path):
    """Acceptance 3 (small grid): E_kin(T)/max E_kin falls ≥ 10× when the activation period
    doubles from T = 30 to T = 60 at the same Q0 — the adiabatic return to balance."""
    ratios = {}
    for T in (30.0, 60.0):
        case = load("conveyor_belt_small.yaml", heating_period=T, time_steps=int(T / 0.01),
                    output_every=100, **QUIET)
        s = run(case, tmp_path)
        assert s["status"] == "ok"
        ratios[T] = s["kinetic_energy_final"] / s["kinetic_energy_max"]
    assert ratios[30.0] < 0.1
    assert ratios[60.0] * 10 <= ratios[30.0]


@pytest.mark.serial
def test_heating_splitting_is_second_order(tmp_path):
    """Strang splitting of the heating substep around Störmer–Verlet: the velocity error at
    t = 3 (strong heating, Q0 = 5, T = 4) against a Δt/8 reference falls ≈ 4× per halving;
    the lagged variant (one force evaluation per step) is first order."""
    def velocities(dt, splitting):
        out = tmp_path / f"{splitting}{dt}"
        out.mkdir()
        case = load("conveyor_belt_small.yaml", heating_Q0=5, heating_period=4, time_dt=dt,
                    time_steps=int(round(3 / dt)), heating_splitting=splitting,
                    output_every=100, **QUIET)
        run(case, out)
        return read_particles(out / "particles_final.h5")["V"]

    for splitting, lo, hi in (("strang", 1.8, 2.6), ("lagged", 0.8, 1.7)):
        ref = velocities(0.0025, splitting)
        e = [np.abs(velocities(dt, splitting) - ref).max() for dt in (0.02, 0.01)]
        assert lo <= np.log2(e[0] / e[1]) <= hi, (splitting, e)
