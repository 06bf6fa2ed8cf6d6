"""Issue 8: the paper's adiabatic invariants in the HPM model (§3.2.3), small versions of
scripts/study_ageostrophic.py and scripts/study_eos.py (docs/adiabatic_balance.md).
In-process runs on PETSc.COMM_WORLD; the long ones run in the serial pass only."""
import numpy as np
import pytest
from conftest import PETSc, load, parallel_only

from hpm_petsc.io.diagnostics import read_diagnostics
from hpm_petsc.run import run_case
from hpm_petsc.studies.ageostrophic import heating_response, slowest_period
from hpm_petsc.studies.eos import probe_response

N_TOP = float(np.sqrt(3.0 / 5.8904))  # buoyancy frequency at the slice's top particle
T_SMALL = 20.0
POST = 1.5  # periods of the slowest wave after the heating (the study: 3)


def run(case, outdir, comm=None):
    outdir.mkdir(parents=True, exist_ok=True)
    s = run_case(case, outdir, comm or PETSc.COMM_WORLD, say=lambda *a: None)
    PETSc.COMM_WORLD.tompi4py().Barrier()
    return s, read_diagnostics(outdir / "diagnostics.h5")


def heated_slice(outdir, f, dt=0.01, profile="bump", **kw):
    """cases/geostrophic_heating_small.yaml at f: ΔE_ag over 1.5 periods of the slowest wave
    (≥ 2 inertial periods for f ≥ 1)."""
    steps = int(round((T_SMALL + POST * slowest_period(f, N_TOP)) / dt)) + 1
    case = load("geostrophic_heating_small.yaml", rotation_f0=f, time_dt=dt, time_steps=steps,
                heating_profile=profile, output_every=max(int(round(0.05 / dt)), 1), **kw)
    s, d = run(case, outdir)
    assert s["status"] == "ok"
    return heating_response(d, T_SMALL, f, POST, N_TOP)


@pytest.fixture(scope="module")
def f_sweep(shared_module_tmp):
    """f = 1, 2, 4, run at 2 ranks (the mpiexec -n 2 pass; test_heated_slice_agrees_across_ranks
    checks the parallel path against one rank)."""
    return {f: heated_slice(shared_module_tmp / f"f{f:g}", f) for f in (1.0, 2.0, 4.0)}


@pytest.mark.once_at_two  # was serial: once, at 2 ranks
def test_ageostrophic_energy_left_by_a_slow_heating_falls_with_f(f_sweep):
    """Acceptance 1, small: starting balanced, the E_ag left after a bump heating over T,
    relative to E_ag's maximum during it, falls steeply as fT grows (the f = 1 → 4 values
    measured: 2.1e-1, 7.0e-2, 1.4e-3 with the 16² slice and T = 20).  E_ag(0) is round-off:
    the initial state is the discrete scheme's own balance."""
    d = {f: r["delta_rel"] for f, r in f_sweep.items()}
    assert all(r["E_ag_initial"] <= 1e-12 * r["E_ag_max"] for r in f_sweep.values())
    assert d[1.0] > d[2.0] > d[4.0] > 0
    assert d[1.0] / d[4.0] >= 30.0  # ≥ 1.5 decades for a 4× change in f
    assert d[1.0] < 0.5


@pytest.mark.once_at_two  # was serial: once, at 2 ranks
def test_what_remains_oscillates_between_f_and_n(f_sweep):
    """The dominant frequency of what the heating leaves is an inertia–gravity frequency:
    between min(f, N) and max(f, N) over the slice (N = √(3g/z), 0.71 … 2.45), not f."""
    for f, r in f_sweep.items():
        lo, hi = min(f, N_TOP), max(f, np.sqrt(3.0 / 0.5))
        assert 0.9 * lo <= r["omega"] <= 1.1 * hi, (f, r["omega"])
    assert f_sweep[4.0]["omega"] < 0.8 * 4.0  # at f = 4 the waves left are buoyancy-limited


@pytest.mark.once_at_two  # was serial: once, at 2 ranks
def test_ageostrophic_change_is_converged_in_the_time_step(shared_tmp, f_sweep):
    """Acceptance 1: a point's Δt error (Δt halved) is ≤ 1/10 of its value."""
    a = f_sweep[2.0]["delta_rel"]  # Δt = 0.01
    b = heated_slice(shared_tmp / "b", 2.0, dt=0.005)["delta_rel"]
    assert abs(a - b) <= 0.1 * b


@pytest.mark.once_at_two  # was serial: once, at 2 ranks
def test_sin2_activation_leaves_less_than_the_bump_at_moderate_ft(shared_tmp, f_sweep):
    """The bump's asymptotics (exp(−c√ωT)) beat sin²'s ((ωT)⁻⁴) only at large ωT; at fT = 40
    the sin² ramp, gentler at its steepest, leaves less."""
    s = heated_slice(shared_tmp / "s", 2.0, profile="sin2")["delta_rel"]
    assert s < f_sweep[2.0]["delta_rel"]


def column_probe(outdir, T, comm=None, steps_after=20.0, dt=0.02, cells=32,
                 case_name="column_probe_heating.yaml", q_int=23.5, **overrides):
    """cases/column_probe_heating.yaml on 32 cells (Δt = 0.02 is stable there): the probe at
    z = 1 heated alone, the same heat over every T (θ 0.5 → 2.8: Q0·T/2 = q_int, 23.5 with
    (3.7)'s Q/π*, 2.3 for column_probe_theta_heating.yaml's dθ/dt = Q); probes recorded every
    5 steps (≈ 40 per oscillation period)."""
    q0 = q_int / (0.5 * T)
    case = load(case_name, grid_cells=f"[{cells}]", time_dt=dt,
                heating_period=T, heating_Q0=q0, time_steps=int(round((T + steps_after) / dt)),
                output_every=50, output_probes_every=5, output_progress="false", **overrides)
    s, d = run(case, outdir, comm)
    assert s["status"] == "ok" and s["max_speed_final"] <= 1e-9  # the column stays at rest
    assert d["probes/time"].shape[0] == case.time.steps // 5 + 1  # output.probes_every
    return probe_response(d, T), d


@pytest.fixture(scope="module")
def probe_ramps(shared_module_tmp):
    return {T: column_probe(shared_module_tmp / f"T{T:g}", T)[0] for T in (50.0, 100.0)}


@pytest.mark.once_at_two  # was serial: once, at 2 ranks
def test_eos_over_omega_changes_by_the_exner_ratio(probe_ramps):
    """Acceptance 2 (what does not hold): heated with θ̇ = Q/π* (3.7), the probe gets more heat
    at the top of its orbit; E_os/ω then changes by π*(Z_eq,end)/π*(Z_eq,0) − 1 (≈ −6 %)
    whatever T, while ω changes by 25 %."""
    r = probe_ramps[100.0]
    assert r["omega_change"] <= -0.2
    assert r["J_net"] == pytest.approx(r["J_net_predicted"], rel=0.15)
    assert r["J_net"] < -0.04
    assert probe_ramps[50.0]["J_net"] == pytest.approx(r["J_net"], rel=0.35)


@pytest.mark.once_at_two  # was serial: once, at 2 ranks
def test_eos_over_omega_pi_is_the_adiabatic_invariant(probe_ramps):
    """Acceptance 2: I_π = I/π*(Z_eq) (I the orbit's action, E_os/ω at small amplitude)
    moves by ≤ 1/10 of E_os's own relative change during the ramp, its deviation falls with
    the ramp length, and it returns to within 0.1 % after the ramp.  E_os/(ω π*) does the
    same but for an offset of the grid (ω at Z_eq against the orbit's mean curvature)."""
    r = probe_ramps[100.0]
    assert r["I_pi_max_dev"] <= 0.1 * abs(r["E_os_change"])
    assert r["J_pi_max_dev"] <= 0.1 * abs(r["E_os_change"])
    assert abs(r["I_pi_net"]) <= 1e-3
    assert probe_ramps[50.0]["I_pi_max_dev"] >= 1.6 * r["I_pi_max_dev"]


@pytest.fixture(scope="module")
def theta_ramps(shared_module_tmp):
    """The same ramps with dθ/dt = Q (heating.rate: theta)."""
    return {T: column_probe(shared_module_tmp / f"theta_T{T:g}", T,
                            case_name="column_probe_theta_heating.yaml", q_int=2.3)[0]
            for T in (50.0, 100.0)}


@pytest.mark.once_at_two
def test_eos_over_omega_is_invariant_when_theta_is_a_slow_parameter(theta_ramps):
    """Acceptance 2 with dθ/dt = Q (heating.rate: theta): θ the same slow function of time all
    along the orbit, the picture in which §3.2.3 proposes E_os/ω.  With ω falling 25 % and
    E_os 25 %, E_os/ω and the action I move by ≤ 1/10 of that during the ramp, I's deviation
    falls with T, and after the ramp I is back within 1e-3 and E_os/ω within 15 % of the
    Exner ratio that (3.7) leaves on it (what is left is the 32-cell spline's curvature
    offset).  I/π*(Z_eq), the invariant of (3.7), changes instead by the inverse Exner ratio."""
    r = theta_ramps[100.0]
    assert r["omega_change"] <= -0.2 and r["E_os_change"] <= -0.2
    assert r["J_max_dev"] <= 0.1 * abs(r["E_os_change"])
    assert r["I_max_dev"] <= 0.1 * abs(r["E_os_change"])
    assert abs(r["I_net"]) <= 1e-3
    assert abs(r["J_net"]) <= 0.15 * abs(r["J_net_predicted"])
    assert r["I_pi_net"] == pytest.approx(1.0 / (1.0 + r["J_net_predicted"]) - 1.0, rel=0.05)
    assert theta_ramps[50.0]["I_max_dev"] >= 1.6 * r["I_max_dev"]


@pytest.fixture(scope="module")
def theta_fine(shared_module_tmp):
    """The T = 50 theta ramp at Δt = 0.01 on 32 and 64 cells: (probe_response, series)."""
    return {cells: column_probe(shared_module_tmp / f"theta_T50_c{cells}_dt0.01", 50.0, dt=0.01,
                                cells=cells, q_int=2.3,
                                case_name="column_probe_theta_heating.yaml")
            for cells in (32, 64)}


@pytest.mark.once_at_two
def test_eos_over_omega_floor_is_a_grid_effect_of_the_state(theta_ramps, theta_fine):
    """What bounds E_os/ω's fall with T (scripts/study_eos_floor.py): (E_os/ω)/I departs from
    its start by an amount set by where Z_eq is (and the orbit's energy), not by how fast θ got
    there.  On 32 cells its largest departure during the ramp is 7.63e-3 at T = 50 and 7.55e-3
    at T = 100 (I's own deviation falls 3.9×, asserted above).  It is the spline grid's, not
    the time step's: at Δt = 0.01 instead of 0.02 it is the same 7.6326e-3 (to 1e-5), and on
    64 cells at that Δt it is 2.56e-3, with the net change after the ramp −1.64e-3 against
    −5.633e-3 (3.0× and 3.4× smaller)."""
    fast, slow = theta_ramps[50.0], theta_ramps[100.0]
    assert slow["J_over_I_max_dev"] == pytest.approx(fast["J_over_I_max_dev"], rel=0.03)
    assert slow["J_over_I_max_dev"] >= 1e-3  # not round-off
    coarse, fine = theta_fine[32][0], theta_fine[64][0]
    assert coarse["J_over_I_max_dev"] == pytest.approx(fast["J_over_I_max_dev"], rel=1e-3)
    assert coarse["J_over_I_net"] == pytest.approx(fast["J_over_I_net"], rel=1e-3)
    assert fine["J_over_I_max_dev"] <= coarse["J_over_I_max_dev"] / 2.5
    assert abs(fine["J_over_I_net"]) <= abs(coarse["J_over_I_net"]) / 2.5


def upward_period(t, x):
    """The period of x's oscillation from its upward crossings of its mean (least squares on
    the linearly interpolated crossing times)."""
    x = x - x.mean()
    i = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    tc = t[i] + (t[i + 1] - t[i]) * (-x[i]) / (x[i + 1] - x[i])
    assert len(tc) >= 4
    return np.polyfit(np.arange(len(tc)), tc, 1)[0]


@pytest.mark.once_at_two
def test_orbit_frequency_and_centre_remove_the_floor_and_the_lag(theta_fine):
    """diagnostics/buoyancy.py's ω_orbit (π over the half period ∫dZ/√(2(E − V)) in the frozen
    field) is the frequency the probe has: after the ramp, on 32 and 64 cells, the period of
    its oscillation gives ω_orbit to 7e-6, where ω = √(θ∂²π*(Z_eq)) is 1.0e-3 and 8.5e-4 above
    it (the spline's curvature at Z_eq, not over the orbit's ±a).  With ω_orbit in place of ω,
    (E_os/ω)/I departs 2.3× (32 cells) and 6.3× (64) less during the ramp: the grid's part of
    E_os/ω's floor goes.  At T = 50 E_os/ω's deviation is mostly the orbit's lag behind the
    accelerating equilibrium; E_os about the lag-corrected centre Z_eq − Z̈_eq/ω² over ω_orbit
    deviates 3.6× (32) and 3.1× (64) less (hpm_petsc/studies/eos.py).  On 64 cells, where the
    orbit (a = 0.06) spans more than a cell, both are the gridless probe's (continuum_probe):
    1.083e-2 against 1.096e-2 and 4.09e-4 against 4.03e-4 (the amplitude part); on 32 cells
    (a < Δz) the departure is still 8× the gridless one."""
    from hpm_petsc.studies.eos import continuum_probe
    gridless = probe_response(continuum_probe(50.0, 0.06, after=20.0), 50.0)
    fine = theta_fine[64][0]
    assert fine["J_centred_max_dev"] == pytest.approx(gridless["J_centred_max_dev"], rel=0.03)
    assert fine["J_orbit_over_I_max_dev"] == pytest.approx(gridless["J_orbit_over_I_max_dev"],
                                                           rel=0.05)
    assert theta_fine[32][0]["J_orbit_over_I_max_dev"] >= 4.0 * gridless["J_orbit_over_I_max_dev"]
    for cells, (r, d) in theta_fine.items():
        t = np.asarray(d["probes/time"])
        after = t > 50.0
        measured = 2.0 * np.pi / upward_period(t[after], d["probes/dz"][after, 0])
        orbit = d["probes/omega_orbit"][after, 0].mean()
        local = d["probes/omega"][after, 0].mean()
        assert measured == pytest.approx(orbit, rel=5e-5)
        assert local / measured - 1.0 >= 5e-4
        assert r["J_orbit_over_I_max_dev"] <= r["J_over_I_max_dev"] / (2.0 if cells == 32 else 5.0)
        assert r["J_centred_max_dev"] <= r["J_max_dev"] / 2.5


@pytest.fixture(scope="module")
def theta_split(shared_module_tmp):
    """theta_fine's 64-cell ramp with heating.splitting strang and lagged: the series."""
    return {sp: column_probe(shared_module_tmp / f"theta_T50_c64_dt0.01_{sp}", 50.0, dt=0.01,
                             cells=64, q_int=2.3, case_name="column_probe_theta_heating.yaml",
                             heating_splitting=sp)[1]
            for sp in ("strang", "lagged")}


@pytest.mark.once_at_two
def test_orbit_lag_is_the_predicted_cross_term_and_the_centre_removes_it(theta_fine,
                                                                          theta_split):
    """The orbit lags behind the accelerating equilibrium (studies/eos.py lag_components): E_os
    about Z_eq carries −Z̈_eq(Z − Z_eq), an oscillation at ω in phase with Z − Z_eq of relative
    size −Z̈_eq a/(ω_orbit J₀).  On 64 cells at T = 50, a = 0.06, the fitted part is that to
    0.1–2.4 % wherever it is ≥ 0.3 of its largest (2.82e-2); about the lag-corrected centre
    Z_c what is left is ≤ 6.9 % of it (the next order at this fast a ramp), the gridless
    probe's to 1.2e-4.  A force that feels θ late holds the orbit Ż_eq τ lower: heating.
    splitting strang (τ = Δt/2) and lagged (τ = Δt) add −ω²Ż_eq τ a/(ω_orbit J₀) about Z_c,
    measured at 0.95–1.08 × that, lagged twice strang to 0.4 %; the case's midpoint heating
    adds none."""
    from hpm_petsc.studies.eos import continuum_probe, lag_components
    T, a, dt = 50.0, 0.06, 0.01
    mid = lag_components(theta_fine[64][1], T, a)
    free = lag_components(continuum_probe(T, a, after=20.0), T, a)
    pred = mid["predicted"]
    peak = np.abs(pred).max()
    big = np.abs(pred) >= 0.3 * peak
    assert peak >= 0.02 and big.sum() >= 5
    np.testing.assert_allclose(mid["about_eq"][big], pred[big], rtol=0.03)
    assert np.abs(mid["about_centre"]).max() <= 0.1 * peak
    assert np.abs(mid["about_centre"] - free["about_centre"]).max() <= 0.01 * peak
    for sp, tau in (("strang", 0.5 * dt), ("lagged", dt)):
        r = lag_components(theta_split[sp], T, a)
        np.testing.assert_allclose((r["about_centre"] - mid["about_centre"])
                                   / (tau * mid["per_lag"]), 1.0, atol=0.1)


@pytest.mark.parametrize("splitting", ["midpoint", "strang", "lagged"])
def test_theta_rate_heating_adds_the_integral_of_q(shared_tmp, splitting):
    """heating.rate: theta heats at dθ/dt = Q, not Q/π*: the probe's θ grows by Q0 ∫s dt =
    Q0 T/2 to round-off (the midpoint and trapezoidal sums of sin² over its period are exact;
    the 10⁴-wide Gaussian is 1 to 1e-9), where (3.7) would give 1/π* ≈ 1/11 of that."""
    T, q0 = 2.0, 0.05
    s, dtheta = probe_theta_change(shared_tmp, load(
        "column_probe_theta_heating.yaml", heating_period=T, heating_Q0=q0,
        heating_splitting=splitting, grid_cells="[32]", time_dt=0.02, time_steps=125,
        output_every=25, output_progress="false"))
    assert s["status"] == "ok" and s["heating_rate"] == "theta"
    assert dtheta[0] == pytest.approx(q0 * 0.5 * T, rel=1e-8)


def test_probe_energy_is_conserved_in_the_resting_column(shared_tmp):
    """E_os about the equilibrium (diagnostics/buoyancy.py) of an unheated probe is the exact
    frozen-field energy: constant to O(Δt²) and ½ω²a² at amplitude a."""
    case = load("column_probe_heating.yaml", heating_Q0=0.0, time_steps=600,
                output_every=100, output_progress="false", probes="[{z: 1.0, dz: 0.03}]")
    s, d = run(case, shared_tmp)
    e = d["probes/E_os"][:, 0]
    om = d["probes/omega"][:, 0]
    assert np.ptp(e) <= 1e-3 * e[0]
    assert e[0] == pytest.approx(0.5 * om[0] ** 2 * 0.03 ** 2, rel=0.05)
    assert np.ptp(om) <= 1e-9 * om[0]  # the equilibrium does not move
    # the orbit's action: E/ω at small amplitude (here 1.2e-3 below it, the field's
    # anharmonicity over ±0.03), and a constant of the motion
    I = d["probes/action"][:, 0]
    assert I[0] == pytest.approx(e[0] / om[0], rel=5e-3)
    assert np.ptp(I) <= 1e-3 * I[0]


def world_and_self(tmp, case):
    """diagnostics.h5 of the case run on COMM_WORLD and on COMM_SELF (every rank its own)."""
    rank = PETSc.COMM_WORLD.getRank()
    world = run(case, tmp / "world")[1]
    self_ = run(case, tmp / f"self{rank}", PETSc.COMM_SELF)[1]
    return world, self_


@parallel_only
def test_probe_series_agree_across_ranks(shared_tmp):
    """The probe diagnostic's Newton runs on the global probe list: the same values at any
    number of ranks (heated probe, 300 steps)."""
    world, self_ = world_and_self(shared_tmp, load(
        "column_probe_heating.yaml", heating_period=10.0, time_steps=300, output_every=100,
        output_progress="false", probes="[{z: 1.0, dz: 0.03}, {z: 2.0, dz: 0.02}]"))
    for k in ("probes/z", "probes/pi_eq"):
        np.testing.assert_allclose(world[k], self_[k], rtol=1e-12, atol=0)
    # ω² = θ ∂²_Zπ*: the resting column's own round-off motion (speeds ~1e-13, different at
    # each rank count) moves the nodal π* by ~1e-12, and ∂²ψ ~ 1/Δz² amplifies that to
    # 1e-10 … 5e-8 in ω (the probe at z = 2, where ∂²_Zπ* = 6/z⁴ is small)
    np.testing.assert_allclose(world["probes/omega"], self_["probes/omega"], rtol=1e-6, atol=0)
    # E_os and δZ are small differences of large values (θπ* ≈ 5 … 40, with the nodal π* off
    # by ~1e-12 as above): their round-off is absolute, ~3e-11 measured
    for k in ("probes/E_os", "probes/dz"):
        np.testing.assert_allclose(world[k], self_[k], rtol=0, atol=2e-10)
    # the orbit's action and frequency: quadratures over the same E_os (relative round-off
    # ≈ 2e-10 / E_os ≈ 1e-6 at these amplitudes)
    for k in ("probes/action", "probes/omega_orbit"):
        np.testing.assert_allclose(world[k], self_[k], rtol=1e-5, atol=0)


def probe_theta_change(tmp, case):
    """Run case; assert every massive θ is unchanged bit for bit (targets: probes) and return
    (summary, the probes' θ change in gid order)."""
    from hpm_petsc.io.state import read_particles
    s, _ = run(case, tmp)
    a = read_particles(tmp / "particles_initial.h5")
    b = read_particles(tmp / "particles_final.h5")
    ia, ib = np.argsort(a["gid"]), np.argsort(b["gid"])
    massive = a["mass"][ia] > 0
    assert np.array_equal(a["theta"][ia][massive], b["theta"][ib][massive])
    return s, b["theta"][ib][~massive] - a["theta"][ia][~massive]


@pytest.mark.parametrize("splitting", ["midpoint", "strang"])
def test_probe_only_heating_leaves_the_column_alone(shared_tmp, splitting):
    """heating.targets: probes heats the massless probes only: every massive θ is unchanged
    bit for bit, the column stays at rest, and the probe's θ grows by ∫Q dt/π* (π* ≈ 11 at
    z = 1; within 1 %)."""
    T, q0 = 2.0, 0.5
    s, dtheta = probe_theta_change(shared_tmp, load(
        "column_probe_heating.yaml", heating_period=T, heating_Q0=q0,
        heating_splitting=splitting, time_steps=300, output_every=100,
        output_progress="false"))
    assert s["max_speed_final"] <= 1e-9
    pi_probe = 10.0 + 1.0 / 1.0 ** 2  # π⁰ at the probe's equilibrium (it barely moves)
    assert dtheta[0] == pytest.approx(q0 * 0.5 * T / pi_probe, rel=0.01)


@parallel_only
def test_heated_slice_agrees_across_ranks(shared_tmp):
    """The heated 2.5D slice and its balance series (E_ag, the ag_mode projections) are the
    same at any number of ranks (300 steps, heating on)."""
    world, self_ = world_and_self(shared_tmp, load(
        "geostrophic_heating_small.yaml", heating_period=3.0, time_steps=300, output_every=50))
    assert world["ageostrophic_energy"][-1] > 0
    # E_ag and the modes are squares / sums of u − u_g, small differences of O(0.1) velocities:
    # their round-off is absolute, on the scale of the largest of them
    modes = ("ag_mode_u_cos", "ag_mode_u_sin", "ag_mode_v_cos", "ag_mode_v_sin")
    mode_scale = max(np.max(np.abs(self_[k])) for k in modes)
    for k, scale in [("ageostrophic_energy", np.max(self_["ageostrophic_energy"])),
                     ("kinetic", self_["kinetic"][0])] + [(k, mode_scale) for k in modes]:
        np.testing.assert_allclose(world[k], self_[k], rtol=1e-10, atol=1e-10 * scale)


def test_smoothed_second_derivative_is_exact_for_a_cubic():
    """studies/eos.py's Z̈_eq: the windowed quadratic (and the cubic at the ends) gives a
    cubic's second derivative to round-off everywhere, averages record noise down, and
    refuses records that are not evenly spaced."""
    from hpm_petsc.studies.eos import smooth_second_derivative
    t = np.arange(0.0, 60.0, 0.05)
    x = 0.3 + 0.2 * t - 1e-3 * t ** 2 + 4e-5 * t ** 3
    d = smooth_second_derivative(t, x, 3.6)
    assert np.max(np.abs(d - (-2e-3 + 24e-5 * t))) <= 1e-9
    noise = 1e-7 * np.random.default_rng(1).standard_normal(t.size)
    raw = np.gradient(np.gradient(noise, t), t)
    assert np.std(smooth_second_derivative(t, noise, 3.6)[72:-72]) <= np.std(raw) / 1000
    with pytest.raises(ValueError, match="evenly spaced"):
        smooth_second_derivative(np.r_[t, t[-1] + 0.07], np.r_[x, x[-1]], 3.6)


@pytest.mark.once_at_two  # 1.5 s of RK4, needed once
def test_continuum_probe_centred_eos_over_omega_falls_as_one_over_t():
    """The probe without the grid (studies/eos.py continuum_probe: RK4 in π⁰ = 10 + 1/Z²,
    dθ/dt = Q0 sin²): ω and E_os change −25 % over the ramp.  E_os about the lag-corrected
    centre over ω_orbit keeps only the first-order adiabatic oscillation: at a = 0.01 its max
    deviation is 5.04e-4, 2.52e-4, 1.30e-4 at T = 400, 800, 1600 (local slopes −1.00, −0.95),
    where E_os/ω about Z_eq falls as T^−1.9 and T^−1.8 (the lag, ∝ 1/(aT²)); the action's net
    change is ≤ 2.3e-5; after the ramp the period of the orbit gives ω_orbit to 1e-5."""
    from hpm_petsc.studies.eos import continuum_probe, probe_response
    Ts = (400.0, 800.0, 1600.0)
    runs = {T: continuum_probe(T, 0.01, after=30.0) for T in Ts}
    r = {T: probe_response(runs[T], T) for T in Ts}
    assert r[400.0]["omega_change"] == pytest.approx(-0.25, abs=0.01)
    centred = np.array([r[T]["J_centred_max_dev"] for T in Ts])
    plain = np.array([r[T]["J_max_dev"] for T in Ts])
    local = np.diff(np.log(centred)) / np.log(2.0)
    assert np.all((local > -1.1) & (local < -0.9))
    assert np.all(np.diff(np.log(plain)) / np.log(2.0) < -1.6)
    assert all(abs(r[T]["I_net"]) <= 3e-5 for T in Ts)
    d = runs[400.0]
    t = d["probes/time"]
    after = t > 400.0
    measured = 2.0 * np.pi / upward_period(t[after], d["probes/dz"][after, 0])
    assert measured == pytest.approx(d["probes/omega_orbit"][after, 0].mean(), rel=1e-5)
