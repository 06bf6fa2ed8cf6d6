"""Acceptance statements of the §2 experiments (Cotter & Reich), measured, not hard-coded."""
import math

import numpy as np
import pytest

from hpm_petsc.adiabatic import fits, sweeps
from hpm_petsc.adiabatic.schema import SlowFastCase, TwoOscillatorsCase, VaryingOscillatorCase


# ---------------------------------------------------------------- §2.5 two oscillators
@pytest.fixture(scope="module")
def fig21():
    """The default Fig. 2.1 sweep (25 eps values in [0.04, 0.1]) of the case file defaults."""
    c = TwoOscillatorsCase()
    eps = c.physics.values()
    assert eps.size >= 25 and eps.min() == pytest.approx(0.04) and eps.max() == pytest.approx(0.1)
    return sweeps.two_oscillators_sweep(eps, t0=c.time.t0, t1=c.time.t1, method=c.integrator.name,
                                        steps_per_period=c.time.steps_per_period)


def test_fig21_decades_and_exponential_fit(fig21):
    dj = np.abs(fig21["dJ"])
    assert fits.decades(dj) >= 5.0
    lo = dj[np.argmin(fig21["eps"])]
    hi = dj[np.argmax(fig21["eps"])]
    assert math.log10(hi / lo) >= 5.0          # between eps = 0.1 and eps = 0.04
    fit = fits.exp_fit(fig21["eps"], fig21["dJ"])
    assert fit["c"] > 0
    assert fit["r2"] >= 0.7


def test_fig21_error_estimates_below_a_tenth(fig21):
    assert np.all(fig21["err_dJ"] < 0.1 * np.abs(fig21["dJ"]))
    assert np.all(fig21["err_dJ1"] < 0.1 * np.abs(fig21["dJ1"]))


def test_fig21_j1_exchanges_while_total_j_is_kept(fig21):
    small = fig21["eps"] <= 0.07 + 1e-12
    assert small.sum() >= 10
    ratio = np.abs(fig21["dJ1"][small]) / np.abs(fig21["dJ"][small])
    assert ratio.min() > 100.0


@pytest.mark.parametrize("eps", [0.04, 0.055, 0.1])
def test_fig21_independent_check_with_adaptive_reference(eps):
    """The symplectic result agrees with the adaptive extrapolation reference within
    the sum of their error estimates, and both estimates are below a tenth of |dJ|."""
    a, _ = sweeps.two_oscillators_run(eps, method="yoshida6", steps_per_period=200)
    b, _ = sweeps.two_oscillators_run(eps, method="gbs", rtol=1e-14, atol=1e-16)
    assert b["err_dJ"] < 0.1 * abs(b["dJ"])
    assert abs(a["dJ"] - b["dJ"]) <= a["err_dJ"] + b["err_dJ"]


# ---------------------------------------------------------------- §2.1 varying oscillator
def test_varying_oscillator_O_eps_bound():
    """Default 25-point sweep eps in [1e-3, 0.1]: max_t |J - J0|/J0 ~ eps on [0, 1]."""
    c = VaryingOscillatorCase()
    eps = c.physics.values()
    sw = sweeps.varying_oscillator_sweep(eps, t0=c.time.t0, t1=c.time.t1, method=c.integrator.name,
                                         steps_per_period=c.time.steps_per_period)
    assert eps.max() / eps.min() >= 10.0
    assert np.all(sw["err_max_rel_dj"] < 0.1 * sw["max_rel_dj"])   # converged integrator
    slope, _, r2 = fits.loglog_slope(sw["eps"], sw["max_rel_dj"])
    assert 0.8 <= slope <= 1.2
    assert r2 > 0.99


@pytest.mark.parametrize("omega,a,b", [("tanh", 0.5, 2.0), ("gauss", 0.5, 1.0)])
def test_varying_oscillator_other_frequencies(omega, a, b):
    # gauss has omega'(0) = 0; the O(eps) statement still holds over t in [0, 1]
    eps = np.geomspace(2e-3, 0.05, 6)
    sw = sweeps.varying_oscillator_sweep(eps, omega=omega, a=a, b=b)
    slope = fits.loglog_slope(sw["eps"], sw["max_rel_dj"])[0]
    assert 0.8 <= slope <= 1.2


def test_verlet_step_size_remark():
    """§2.1: Störmer–Verlet with dt = O(eps^2) reproduces the O(eps) bound, while with
    dt = O(eps) the J error is dominated by an eps-independent O((dt/eps)^2) term."""
    eps = np.array([0.03, 0.01, 0.003, 0.001])
    t = sweeps.verlet_step_table(eps, dt_eps=0.2, dt_eps2=2.0)
    dev = np.abs(t["sv_dt_eps2"] - t["ref"]) / t["ref"]
    assert np.all(dev < 0.1)
    assert dev[-1] < dev[0] / 10          # the O(eps^2)-step error vanishes as eps -> 0
    assert 0.8 <= fits.loglog_slope(eps, t["sv_dt_eps2"])[0] <= 1.2
    assert abs(fits.loglog_slope(eps, t["sv_dt_eps"])[0]) < 0.2        # plateau
    assert t["sv_dt_eps"][-1] > 10 * t["ref"][-1]


# ---------------------------------------------------------------- §2.2 slow-fast
@pytest.fixture(scope="module")
def slowfast():
    c = SlowFastCase()
    eps = c.physics.values()
    assert eps.max() / eps.min() >= 10.0
    return sweeps.slow_fast_sweep(eps, t0=c.time.t0, t1=c.time.t1, method=c.integrator.name,
                                  steps_per_period=c.time.steps_per_period)


def test_slow_fast_reduced_dynamics(slowfast):
    sw = slowfast
    for col in ("max_dist", "max_dered", "max_dj"):
        assert np.all(sw["err_" + col] < 0.1 * sw[col])
    assert fits.loglog_slope(sw["eps"], sw["max_dist"])[0] >= 0.8
    assert fits.loglog_slope(sw["eps"], sw["max_dered"])[0] >= 0.8
    # the energy itself is conserved to integration accuracy
    assert np.all(sw["max_de"] < 1e-3 * sw["max_dered"])


def test_slow_fast_generic_phase_and_other_k():
    """Generic fast phase (J correction O(eps) at t0) and K = cosh: still >= O(eps)."""
    eps = np.geomspace(4e-3, 0.08, 6)
    for kw in (dict(phase=1.0), dict(k="cosh", k_a=1.0, v_q=0.5)):
        sw = sweeps.slow_fast_sweep(eps, **kw)
        assert fits.loglog_slope(eps, sw["max_dist"])[0] >= 0.8
        assert fits.loglog_slope(eps, sw["max_dered"])[0] >= 0.8
        assert np.all(sw["err_max_dist"] < 0.1 * sw["max_dist"])
