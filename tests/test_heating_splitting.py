"""The midpoint heating splitting (stepping/base.py): heating at mid-drift, fused into the deposit.

- the fused kernel (kernels/heat_deposit.py) equals its definition, θ += h[f − (h/2)V·∇f] with
  f = Q/P (∇f by finite differences to 1e-7, and to 1e-13 from the generic gradient gather and
  ∇Q in closed form), followed by the plain deposit (1e-13), in d = 1, 2, 3, walls included;
- the splitting is second order against an independent reference (Richardson extrapolation of
  the exact Strang splitting), with one force evaluation per step.
"""
import numpy as np
import pytest

from conftest import PETSc, load
from hpm_petsc.grid import Grid
from hpm_petsc.io.state import read_particles
from hpm_petsc.kernels import kernel_set
from hpm_petsc.physics.heating import ConveyorBelt
from hpm_petsc.run import run_case

QUIET = dict(output_progress="false", output_plots="false", output_field_times="[]")
TWO_PI = 2.0 * np.pi


class Section:  # the heating section's fields, as ConveyorBelt reads them
    def __init__(self, dim):
        self.Q0, self.sigma, self.period, self.profile = 2.0, 0.8, 4.0, "sin2"
        self.heat_centre = [4.7, 3.0, 3.1][:dim]
        self.cool_centre = [1.6, 2.0, 3.2][:dim]


def _setup(dim, rng):
    cells = {1: (16,), 2: (16, 12), 3: (8, 6, 7)}[dim]
    periodic = {1: (0,), 2: (1, 0), 3: (1, 0, 0)}[dim]
    grid = Grid(PETSc.COMM_SELF, [0.0] * dim, [TWO_PI] * dim, cells, periodic)
    n = 400
    X = rng.uniform(0.0, TWO_PI, (n, dim))
    X[:20, -1] = rng.uniform(0.0, 0.3, 20)            # near the floor: folded stencils
    X[20:40, -1] = TWO_PI - rng.uniform(0.0, 0.3, 20)  # near the lid
    vdim = 3 if dim == 2 else dim
    V = rng.normal(size=(n, vdim))
    vmap = np.array([0, 2] if dim == 2 else range(dim), dtype=np.int64)
    m = rng.uniform(0.5, 1.5, n)
    th = rng.uniform(1.0, 2.0, n)
    vec = grid.global_vec()  # P > 0, its ghosts consistent with their owners
    vec.getArray()[:] = 1.0 + rng.uniform(0.0, 0.5, vec.getLocalSize())
    P = grid.to_local(vec).getArray().copy()
    vec.destroy()
    return grid, X, V, vmap, m, th, P


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_fused_heat_deposit_matches_its_definition(dim):
    rng = np.random.default_rng(7 + dim)
    grid, X, V, vmap, m, th, P = _setup(dim, rng)
    heating = ConveyorBelt(Section(dim), grid)
    geometry = grid.kernel_args()
    h, t, scale = 0.05, 1.3, 0.7
    ks = kernel_set(dim, 3)

    def interp(Y):
        val = np.zeros(Y.shape[0])
        assert ks.interpolate(Y, P, *geometry, val) == -1
        return val

    def Q(Y):  # the heating profile's spatial part, times Q0 s(t)
        d = [Y - np.asarray(c) for c in (heating.heat, heating.cool)]
        for dd in d:
            for a in range(dim):
                if grid.periodic[a]:
                    dd[:, a] -= TWO_PI * np.round(dd[:, a] / TWO_PI)
        g = [np.exp(-np.sum(dd ** 2, axis=1) / (2 * heating.sigma ** 2)) for dd in d]
        return heating.Q0 * heating.profile(t) * (g[0] - g[1])

    # the definition: f = Q/P, ∇f by central differences (ε = 1e-6: error ~1e-11 relative)
    f = Q(X) / interp(X)
    grad = np.zeros((X.shape[0], dim))
    eps = 1e-6
    inside = np.ones(X.shape[0], bool)
    for a in range(dim):
        e = np.zeros(dim)
        e[a] = eps
        lo_ok = X[:, a] - eps >= 0.0
        hi_ok = X[:, a] + eps <= TWO_PI
        inside &= lo_ok & hi_ok
        Xp, Xm = np.clip(X + e, 0, TWO_PI), np.clip(X - e, 0, TWO_PI)
        grad[:, a] = (Q(Xp) / interp(Xp) - Q(Xm) / interp(Xm)) / (2 * eps)
    vdot = np.einsum("kd,kd->k", V[:, vmap], grad)
    want_th = th + h * (f - 0.5 * h * vdot)

    th_got = th.copy()
    out = np.zeros_like(P)
    k, status = heating.heat_deposit(X, V, vmap, m, th_got, scale, P, h, t, geometry, out)
    assert (k, status) == (-1, 0)
    rel = np.abs(th_got - want_th)[inside] / np.abs(want_th[inside] - th[inside]).max()
    assert rel.max() < 1e-7, rel.max()  # finite-difference accuracy of ∇f
    # and exactly (1e-13) against the generic kernels: ∇P gathered, ∇Q in closed form
    gradP = np.zeros((X.shape[0], dim))
    assert ks.gradient(X, P, *geometry, gradP) == -1
    p = interp(X)
    gradQ = np.zeros_like(gradP)
    for sign, c in ((1.0, heating.heat), (-1.0, heating.cool)):
        dd = X - np.asarray(c)
        for a in range(dim):
            if grid.periodic[a]:
                dd[:, a] -= TWO_PI * np.round(dd[:, a] / TWO_PI)
        gk = np.exp(-np.sum(dd ** 2, axis=1) / (2 * heating.sigma ** 2))
        gradQ -= sign * heating.Q0 * heating.profile(t) * dd * (gk / heating.sigma ** 2)[:, None]
    exact = th + h * (f - 0.5 * h * np.einsum("kd,kd->k", V[:, vmap], (gradQ - f[:, None] * gradP)
                                                / p[:, None]))
    rel = np.abs(th_got - exact) / np.abs(exact - th).max()
    assert rel.max() < 1e-13, rel.max()
    # the deposit part: exactly the plain deposit of scale·m·θ_new
    ref = np.zeros_like(P)
    assert ks.deposit(X, scale * m * th_got, *geometry, ref) == -1
    assert np.abs(out - ref).max() <= 1e-13 * np.abs(ref).max()
    # V = 0: no Taylor term, θ += h Q/P to round-off
    th0 = th.copy()
    heating.heat_deposit(X, np.zeros_like(V), vmap, m, th0, scale, P, h, t, geometry,
                         np.zeros_like(P))
    assert np.abs(th0 - (th + h * f)).max() <= 1e-13 * np.abs(h * f).max()
    grid.destroy()


def test_fused_heat_deposit_refuses_nonpositive_P_and_off_grid():
    rng = np.random.default_rng(3)
    grid, X, V, vmap, m, th, P = _setup(2, rng)
    heating = ConveyorBelt(Section(2), grid)
    geometry = grid.kernel_args()
    bad = P.copy()
    bad[:] = -1.0
    th1 = th.copy()
    k, status = heating.heat_deposit(X, V, vmap, m, th1, 1.0, bad, 0.1, 1.0, geometry,
                                     np.zeros_like(P))
    assert (k, status) == (0, 2) and th1[0] == th[0]
    X2 = X.copy()
    X2[5, 1] = 7.0  # above the lid
    out = np.zeros_like(P)
    k, status = heating.heat_deposit(X2, V, vmap, m, th.copy(), 1.0, P, 0.1, 1.0, geometry, out)
    assert (k, status) == (5, 1)
    grid.destroy()


@pytest.mark.serial
def test_midpoint_heating_is_second_order_against_independent_reference(tmp_path):
    """Issue 9, acceptance 2: strong heating (Q0 = 5, T = 4) on the small belt, velocity at
    t = 3.  Reference: Richardson extrapolation (4 S_{Δt/2} − S_Δt)/3 of the exact Strang
    splitting at Δt = 0.01, 0.005 (another scheme; its own error ≈ 1e-7 against the midpoint
    errors 8.8e-5, 2.2e-5, 5.5e-6).  Measured orders 1.986, 2.003; the midpoint error is 5.7×
    smaller than Strang's at the same Δt."""
    def velocities(dt, splitting):
        out = tmp_path / f"{splitting}{dt}"
        out.mkdir()
        case = load("conveyor_belt_small.yaml", heating_Q0=5, heating_period=4, time_dt=dt,
                    time_steps=int(round(3 / dt)), heating_splitting=splitting,
                    output_every=1000, **QUIET)
        run_case(case, out, PETSc.COMM_WORLD, say=lambda *a: None)
        return read_particles(out / "particles_final.h5")["V"]

    s1, s2 = velocities(0.01, "strang"), velocities(0.005, "strang")
    ref = (4.0 * s2 - s1) / 3.0
    err = [np.abs(velocities(dt, "midpoint") - ref).max() for dt in (0.04, 0.02, 0.01)]
    orders = [np.log2(err[i] / err[i + 1]) for i in range(2)]
    assert all(o >= 1.8 for o in orders), (err, orders)
    assert all(o <= 2.2 for o in orders), (err, orders)
    assert err[2] < 0.5 * np.abs(s1 - ref).max()  # better than Strang at the same Δt
