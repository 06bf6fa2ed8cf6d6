"""Integrator correctness: observed order of convergence, tolerance proportionality,
symplectic energy behaviour, compensated summation."""
import numpy as np
import pytest

from hpm_petsc.adiabatic import problems as P
from hpm_petsc.adiabatic.integrators import ORDER, integrate

# smooth, non-stiff, time-dependent and nonlinear test problem: §2.5 system at eps = 0.5
# with small data (large data make the repulsive cubic coupling blow up)
PAR = P.to_params(0.5)
Q0 = np.array([0.1, -0.05])
V0 = np.array([0.3, 0.2])
T0, T1 = -2.0, 2.0


def _state(r):
    return np.r_[r.q, r.p]


@pytest.fixture(scope="module")
def reference():
    a = integrate(P.TWO_OSCILLATORS, PAR, Q0, V0, T0, T1, "yoshida6", nsteps=8000)
    b = integrate(P.TWO_OSCILLATORS, PAR, Q0, V0, T0, T1, "gbs", rtol=1e-14, atol=1e-14)
    # two independent methods agree: the reference is good to ~1e-13
    assert np.abs(_state(a) - _state(b)).max() < 1e-12
    return _state(a)


@pytest.mark.parametrize("method,steps", [("verlet", (200, 400, 800)),
                                          ("yoshida4", (50, 100, 200)),
                                          ("yoshida6", (25, 50, 100)),
                                          ("rk4", (50, 100, 200))])
def test_observed_order(reference, method, steps):
    errs = [np.abs(_state(integrate(P.TWO_OSCILLATORS, PAR, Q0, V0, T0, T1, method, nsteps=n))
                   - reference).max() for n in steps]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert errs[-1] > 1e-12          # still above round-off: the order is measurable
    assert abs(orders[-1] - ORDER[method]) < 0.2, (method, errs, orders)


@pytest.mark.parametrize("columns", [2, 3])
def test_gbs_fixed_step_order(reference, columns):
    steps = (80, 160) if columns == 2 else (40, 80)
    errs = [np.abs(_state(integrate(P.TWO_OSCILLATORS, PAR, Q0, V0, T0, T1, "gbs", h=(T1 - T0) / n,
                                    adaptive=False, columns=columns)) - reference).max()
            for n in steps]
    order = np.log2(errs[0] / errs[1])
    assert errs[-1] > 1e-12
    assert abs(order - 2 * columns) < 0.2, (errs, order)


def test_gbs_tolerance_proportionality(reference):
    errs = []
    for tol in (1e-6, 1e-8, 1e-10, 1e-12):
        r = integrate(P.TWO_OSCILLATORS, PAR, Q0, V0, T0, T1, "gbs", rtol=tol, atol=tol)
        e = np.abs(_state(r) - reference).max()
        errs.append(e)
        assert e < 100 * tol
    slope = np.polyfit(np.log10([1e-6, 1e-8, 1e-10, 1e-12]), np.log10(errs), 1)[0]
    assert 0.8 < slope < 1.2


def test_blowup_is_reported():
    # eps = 1 with O(1) data: the repulsive (y2-y1)^3 coupling blows up in finite time
    with pytest.raises((FloatingPointError, RuntimeError)):
        integrate(P.TWO_OSCILLATORS, P.to_params(1.0), np.array([0.3, -0.2]), np.array([1.0, 0.5]),
                  -2.0, 2.0, "gbs", rtol=1e-8, atol=1e-8, max_steps=20000)


def test_symplectic_energy_bounded_rk4_drifts():
    """Autonomous slow-fast system at dt = 0.1 eps: the energy error of the symplectic
    methods stays bounded (same max error on [0, 20] and [0, 100]); RK4 drifts
    secularly (error grows ~ linearly with time)."""
    eps = 0.05
    par = P.sf_params(eps)
    q0, p0 = P.sf_initial(1.0, 0.0, 1.0, eps=eps)
    out = {}
    for m in ("verlet", "yoshida4", "rk4"):
        for T in (20.0, 100.0):
            r = integrate(P.SLOW_FAST, par, q0, p0, 0.0, T, m, nsteps=int(round(T / (0.1 * eps))))
            out[m, T] = (r.dmax[3] / r.d0[3], abs(r.d1[3] - r.d0[3]) / r.d0[3])
    for m in ("verlet", "yoshida4"):
        assert out[m, 100.0][0] < 1.2 * out[m, 20.0][0]
    assert out["rk4", 100.0][1] > 4.0 * out["rk4", 20.0][1]
    assert out["rk4", 100.0][1] > 10.0 * out["yoshida4", 100.0][0]


def test_compensated_summation_reduces_roundoff():
    """Many tiny steps: compensated updates keep the round-off error of J(t1) small."""
    eps = 0.04
    par = P.to_params(eps)
    q0, p0 = P.to_initial()
    ref = integrate(P.TWO_OSCILLATORS, par, q0, p0, -10, 10, "yoshida6", nsteps=80000)
    fine_c = integrate(P.TWO_OSCILLATORS, par, q0, p0, -10, 10, "yoshida6", nsteps=640000)
    fine_n = integrate(P.TWO_OSCILLATORS, par, q0, p0, -10, 10, "yoshida6", nsteps=640000,
                       compensated=False)
    err_c = abs(fine_c.d1[1] - ref.d1[1])
    err_n = abs(fine_n.d1[1] - ref.d1[1])
    assert err_c < 1e-13
    assert err_n > 10 * err_c
