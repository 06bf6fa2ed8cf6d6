"""The 2D vertical slice (issue 3) on the small conveyor belt (32×32, 14 976 particles):
rest, energy consistency of the smoothed force, serial/parallel agreement, heating, blow-up."""
import json

import numpy as np
import pytest
from conftest import CASES, PETSc, cli_in_process, load, parallel_only

from hpm_petsc.io.diagnostics import read_diagnostics
from hpm_petsc.io.fields import read_fields
from hpm_petsc.io.state import read_particles
from hpm_petsc.run import run_case as run_column

QUIET = dict(output_progress="false", output_plots="false", output_field_times="[]")


def run(case, outdir, comm=None):
    return run_column(case, outdir, comm or PETSc.COMM_WORLD, say=lambda *a: None)


@pytest.mark.mpi_passes
def test_resting_slice_stays_at_rest(shared_tmp):
    """Acceptance 1: Q0 = 0, max speed ≤ 1e-9 over T = 30 (with α = 0.3927 smoothing), in
    1500 steps of Δt = 0.02, twice the case's: the balance is the discrete one at any Δt
    (measured max speed 5.7e-12, and 5.1e-12 over 3000 steps of 0.01)."""
    s = run(load("conveyor_belt_small.yaml", heating_Q0=0, time_dt=0.02, time_steps=1500,
                 output_every=250, **QUIET), shared_tmp)
    assert s["status"] == "ok" and s["steps"] == 1500
    assert s["max_speed_final"] <= 1e-9
    assert np.max(read_diagnostics(shared_tmp / "diagnostics.h5")["max_speed"]) <= 1e-9


def energy_error(shared_tmp, dt, t_end, consistent=True):
    case = load("conveyor_belt_small.yaml", heating_Q0=0, perturbation_kind="velocity",
                perturbation_amplitude=0.01, perturbation_kx=1, time_dt=dt,
                time_steps=int(round(t_end / dt)), output_every=max(int(round(0.1 / dt)), 1),
                smoothing_consistent=str(consistent).lower(), **QUIET)
    s = run(case, shared_tmp)
    d = read_diagnostics(shared_tmp / "diagnostics.h5")
    return (d["total"] - d["total"][0]) / s["energy_scale"], d["time"]


@pytest.mark.serial  # three runs: once is enough
def test_smoothed_force_conserves_energy_at_second_order(shared_tmp):
    """Acceptance 2: heating off, smooth perturbation: no drift over T = 30, error falls
    3.5–4.5× when Δt halves; with the second smoothing left out it does not converge.  Δt =
    0.02 (twice the case's; 1500 steps) and 0.01.  The Δt/2 and the inconsistent runs cover
    the first eighth (t ≤ 3.75), compared with the Δt run over the same window: by then the
    error has reached 87 % of its maximum over T and the full-length run shows it does not
    grow (measured ratio 3.80 over t ≤ 3.75, 3.87 over t ≤ 7.5, and 3.94 with Δt = 0.01 /
    0.005 over t ≤ 7.5; the inconsistent run's error by t = 3.75 is 333× the consistent one's
    over t ≤ 30, 695× by t = 7.5, 2300× by t = 7.5 at Δt = 0.01)."""
    e1, t1 = energy_error(shared_tmp, 0.02, 30.0)
    half = len(e1) // 2
    assert np.abs(e1[half:]).max() < 1.5 * np.abs(e1[:half]).max()
    window = 3.75
    first = np.abs(e1[t1 <= window + 1e-9]).max()
    e2, _ = energy_error(shared_tmp, 0.01, window)
    ratio = first / np.abs(e2).max()
    assert 3.5 <= ratio <= 4.5, ratio
    bad, _ = energy_error(shared_tmp, 0.02, window, consistent=False)
    assert np.abs(bad).max() > 100 * np.abs(e1).max()


def agree(a, b, rel_v=1e-9):
    """Ranks agree: X (≤ 2π) and θ (≤ 10²) to 1e-10 absolutely, V relative to max |V|.  Not
    1e-10 relative: the rank-count differences in V are an absolute ≈ 2–3e-13 after 200 steps
    whatever |V| and whatever the smoothing rtol (1e-10 or 1e-14) — round-off of the force,
    whose terms are O(g) while the net is O(|V|/t): measured relative 3.1e-10 / 3.5e-10 at 2 / 3
    ranks with Q0 = 5 (max |V| 7.5e-4), 4.0e-9 / 3.7e-9 with the case's Q0 = 0.5 (7.5e-5)."""
    for key in ("X", "theta"):
        assert np.abs(a[key] - b[key]).max() < 1e-10, key
    assert np.abs(a["V"] - b["V"]).max() <= rel_v * np.abs(b["V"]).max()


@parallel_only
def test_small_conveyor_belt_parallel_matches_serial(shared_tmp):
    """Acceptance 6 (in process): COMM_WORLD (2–3 ranks) vs COMM_SELF agree to 1e-10 over 200
    steps with heating and smoothing (X and θ absolutely, V relative to max |V|); particle
    count and masses exactly conserved."""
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
    agree(a, b)
    assert np.array_equal(a["mass"], b["mass"])
    start = read_particles(par / "particles_initial.h5")
    assert np.array_equal(start["gid"], a["gid"]) and np.array_equal(start["mass"], a["mass"])
    assert sp["particles_final"] == ss["particles_final"] == sp["particles"]
    assert sp["kinetic_energy_final"] > 1e-8  # the heating did set the fluid in motion


@parallel_only
def test_cli_ranks_1_2_3_agree(shared_tmp):
    """Acceptance 6: the command line (cli.main in process on COMM_WORLD: the mpiexec -n 2 and
    -n 3 passes) agrees with one rank (run_case on COMM_SELF) to 1e-10 over 200 steps of the
    small belt; summary, particle count and masses exact.  (`mpiexec -n 4 python -m
    hpm_petsc` against one rank: test_rotation's decomposition test; `mpiexec -n 2 python -m
    hpm_petsc` runs in test_signals and test_restart.)"""
    mpi = PETSc.COMM_WORLD.tompi4py()
    n = mpi.size
    ref, d = shared_tmp / "n1", shared_tmp / f"n{n}"
    if mpi.rank == 0:
        ref.mkdir()
        run(load("conveyor_belt_small.yaml", time_steps=200, output_plots="false",
                 output_progress="false"), ref, PETSc.COMM_SELF)
    mpi.Barrier()
    res = cli_in_process(CASES / "conveyor_belt_small.yaml", "-time_steps", 200,
                         "-output_dir", d, "-output_plots", "false")
    assert res.returncode == 0, res.stderr
    out = {1: read_particles(ref / "particles_final.h5"),
           n: read_particles(d / "particles_final.h5")}
    s = json.loads((d / "summary.json").read_text())
    assert s["ranks"] == n
    assert s["mass_final"] == s["mass_initial"] and s["particles_final"] == s["particles"]
    start = read_particles(d / "particles_initial.h5")
    assert np.array_equal(start["gid"], out[n]["gid"])          # none lost or duplicated
    assert np.array_equal(start["mass"], out[n]["mass"])        # masses exactly conserved
    agree(out[n], out[1], rel_v=1e-8)  # Q0 = 0.5: |V| ≤ 7.5e-5 (see agree)
    assert np.array_equal(out[n]["mass"], out[1]["mass"])
    assert np.array_equal(out[n]["gid"], out[1]["gid"])
    mpi.Barrier()


ACTIVATION_DT = 0.04  # E_kin(T)/max E_kin: 0.0782 / 0.00171 at Δt = 0.04, 0.0772 / 0.00168 at 0.01


def activation_run(tmp, T, **kw):
    case = load("conveyor_belt_small.yaml", heating_period=T, time_dt=ACTIVATION_DT,
                time_steps=int(round(T / ACTIVATION_DT)), output_every=25,
                output_progress="false", output_plots="false", **kw)
    s = run(case, tmp)
    assert s["status"] == "ok"
    return s


@pytest.fixture(scope="module")
def belt_T30(shared_module_tmp):
    """The small belt heated over T = 30 at Δt = 0.04 (the case's 0.01 is set by the paper's
    grid; on 32×32 the measured ratios below change by ≤ 2% from Δt = 0.01 to 0.04), with the
    field at t = 15 — shared by the circulation and the adiabatic-return tests."""
    s = activation_run(shared_module_tmp, 30.0, output_field_times="[15.0]")
    d = read_diagnostics(shared_module_tmp / "diagnostics.h5")
    return s, read_fields(shared_module_tmp / "fields.h5"), d


@pytest.mark.serial  # once is enough
def test_heating_drives_the_conveyor_belt(belt_T30, tmp_path):
    """The circulation of Fig. 3.1: rising over the heating, sinking over the cooling; the
    response is linear in the (weak) heating — w ≈ 3e-3 is far below the sound speed and the
    θ anomaly small — so max E_kin up to t = 15 is 4× that of the belt heated at Q0/2, to 1e-3
    (measured 3.9993 at Δt = 0.04 and at 0.01; max E_kin = 3.1e-5)."""
    s, f, d = belt_T30
    nx, nz = (int(n) for n in f["nodes"])
    assert f["time"][0] == pytest.approx(15.0)
    w = f["w"][0].reshape(nz, nx)
    x = np.arange(nx) * 2 * np.pi / nx
    z = np.linspace(0, 2 * np.pi, nz)
    iz = np.argmin(np.abs(z - np.pi))
    hot, cold = np.argmin(np.abs(x - 1.5 * np.pi)), np.argmin(np.abs(x - 0.5 * np.pi))
    assert w[iz, hot] > 0 > w[iz, cold]
    assert w[iz, hot] > 0.5 * np.abs(w).max()
    # half the heating rate, same activation, up to t = 15
    Q0 = load("conveyor_belt_small.yaml").heating.Q0
    half = load("conveyor_belt_small.yaml", heating_Q0=Q0 / 2, heating_period=30.0,
                time_dt=ACTIVATION_DT, time_steps=int(round(15.0 / ACTIVATION_DT)),
                output_every=25, output_progress="false", output_plots="false",
                output_field_times="[]")
    run(half, tmp_path)
    dh = read_diagnostics(tmp_path / "diagnostics.h5")
    early = d["time"] <= 15.0 + 1e-9
    assert np.array_equal(dh["time"], d["time"][early])
    ratio = d["kinetic"][early].max() / dh["kinetic"].max()
    assert ratio == pytest.approx(4.0, rel=1e-3), ratio


@pytest.mark.serial  # in process, on the paper's grid: once is enough
def test_alpha_zero_blows_up_with_a_message(shared_tmp):
    """Acceptance 4: α = 0 at Δt = 0.01 on the paper's grid is unstable (acoustic CFL; it
    blows up within ~40 steps): status 3, one line naming the step and the likely cause, the
    diagnostics so far intact, no NaN result reported as success (through cli.main)."""
    out = shared_tmp / "o"
    res = cli_in_process(CASES / "conveyor_belt.yaml", "-smoothing_alpha", "0", "-time_steps",
                         3000, "-output_dir", out, "-output_plots", "false",
                         "-output_field_times", "[]")
    assert res.returncode == 3
    line = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(line) == 1 and "blow-up at step" in line[0] and "smoothing_alpha" in line[0]
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "blow-up" and 0 < s["steps"] < 3000
    d = read_diagnostics(out / "diagnostics.h5")
    assert np.all(np.isfinite(d["total"])) and len(d["time"]) >= 1


@pytest.mark.serial
def test_slower_activation_returns_closer_to_balance(belt_T30, tmp_path):
    """Acceptance 3 (small grid): E_kin(T)/max E_kin falls ≥ 10× when the activation period
    doubles from T = 30 to T = 60 at the same Q0 — the adiabatic return to balance (measured
    0.078 and 0.0017)."""
    s30 = belt_T30[0]
    s60 = activation_run(tmp_path, 60.0, output_field_times="[]")
    ratios = {T: s["kinetic_energy_final"] / s["kinetic_energy_max"]
              for T, s in ((30.0, s30), (60.0, s60))}
    assert ratios[30.0] < 0.1
    assert ratios[60.0] * 10 <= ratios[30.0]


@pytest.mark.serial
def test_heating_splitting_is_second_order(tmp_path):
    """Strang splitting of the heating substep around Störmer–Verlet is second order, the
    lagged variant (one force evaluation per step) first order: the velocity at t = 3 (strong
    heating, Q0 = 5, T = 4) at Δt = 0.04, 0.02, 0.01, order log2(|V₀.₀₄ − V₀.₀₂|/|V₀.₀₂ − V₀.₀₁|)
    (Richardson: no reference solution, whose own error would bias the estimate; measured
    1.960 and 0.985, and 1.98–1.99 / 0.97–0.99 at smaller Δt)."""
    def velocities(dt, splitting):
        out = tmp_path / f"{splitting}{dt}"
        out.mkdir()
        case = load("conveyor_belt_small.yaml", heating_Q0=5, heating_period=4, time_dt=dt,
                    time_steps=int(round(3 / dt)), heating_splitting=splitting,
                    output_every=100, **QUIET)
        run(case, out)
        return read_particles(out / "particles_final.h5")["V"]

    for splitting, lo, hi in (("strang", 1.9, 2.1), ("lagged", 0.9, 1.1)):
        v = [velocities(dt, splitting) for dt in (0.04, 0.02, 0.01)]
        order = np.log2(np.abs(v[0] - v[1]).max() / np.abs(v[1] - v[2]).max())
        assert lo <= order <= hi, (splitting, order)
