"""The midpoint heating splitting (stepping/base.py): heating at mid-drift, one force evaluation.

- the gather that gives the accelerations also gives π* at the particles and the closing kick
  (kernels.accelerations_value): π* equal to the interpolation kernel to 1e-13, V to the
  separate kick to 1e-15, A as the plain accelerations kernel (to an ulp), in d = 1, 2, 3,
  walls included;
- the substep (kernels/midpoint_heat.py) equals its definition θ += Δt Q(X − (Δt/2)V)/P,
  P = 1.5 π_now − 0.5 π_prev, to 1e-13, moves π_now into π_prev, refuses P ≤ 0;
- its θ update fused into the deposit (kernels.deposit_heated, the Störmer–Verlet step's path)
  equals the update followed by the deposit of mθ·scale, to 1e-13, walls included, and
  refuses P ≤ 0 at that particle;
- the splitting is second order against an independent reference (Richardson extrapolation of
  the exact Strang splitting), with one force evaluation per step.
"""
import numpy as np
import pytest

from conftest import PETSc, load
from hpm_petsc.grid import Grid
from hpm_petsc.io.state import read_particles
from hpm_petsc.kernels import generic_kernel_set, kernel_set
from hpm_petsc.physics.heating import ConveyorBelt
from hpm_petsc.run import run_case

QUIET = dict(output_progress="false", output_plots="false", output_field_times="[]")
TWO_PI = 2.0 * np.pi


class Section:  # the heating section's fields, as ConveyorBelt reads them
    def __init__(self, dim):
        self.Q0, self.sigma, self.period, self.profile = 2.0, 0.8, 4.0, "sin2"
        self.heat_centre = [4.7, 3.0, 3.1][:dim]
        self.cool_centre = [1.6, 2.0, 3.2][:dim]


def _setup(dim, rng, n=400):
    cells = {1: (16,), 2: (16, 12), 3: (8, 6, 7)}[dim]
    periodic = {1: (0,), 2: (1, 0), 3: (1, 0, 0)}[dim]
    grid = Grid(PETSc.COMM_SELF, [0.0] * dim, [TWO_PI] * dim, cells, periodic)
    X = rng.uniform(0.0, TWO_PI, (n, dim))
    X[:20, -1] = rng.uniform(0.0, 0.3, 20)            # near the floor: folded stencils
    X[20:40, -1] = TWO_PI - rng.uniform(0.0, 0.3, 20)  # near the lid
    vdim = 3 if dim == 2 else dim
    V = rng.normal(size=(n, vdim))
    vmap = np.array([0, 2] if dim == 2 else range(dim), dtype=np.int64)
    vec = grid.global_vec()  # a field > 0 with ghosts consistent with their owners
    vec.getArray()[:] = 1.0 + rng.uniform(0.0, 0.5, vec.getLocalSize())
    P = grid.to_local(vec).getArray().copy()
    P.setflags(write=False)  # read-only, as the engine passes fields (the same compiled kernels)
    vec.destroy()
    return grid, X, V, vmap, P


def _heated(dim, seed):
    """_setup's particles with the heating of Section(dim), θ and the two π* values."""
    rng = np.random.default_rng(seed)
    grid, X, V, vmap, _ = _setup(dim, rng)
    n = X.shape[0]
    th = rng.uniform(1.0, 2.0, n)
    now, prev = rng.uniform(1.0, 1.5, n), rng.uniform(1.0, 1.5, n)
    return rng, grid, X, V, vmap, ConveyorBelt(Section(dim), grid), th, now, prev


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("which", ["fast", "generic"])
def test_gather_gives_pi_star_at_the_particles(dim, which):
    rng = np.random.default_rng(11 + dim)
    grid, X, V, vmap, P = _setup(dim, rng)
    ks = kernel_set(dim, 3) if which == "fast" else generic_kernel_set(dim, 3)
    geometry = grid.kernel_args()
    th = rng.uniform(1.0, 2.0, X.shape[0])
    A0, A1 = np.zeros(X.shape), np.zeros(X.shape)
    val, ref = np.zeros(X.shape[0]), np.zeros(X.shape[0])
    assert ks.accelerations(X, P, th, 0.7, *geometry, A0) == -1
    V1, h = V.copy(), 0.05
    assert ks.accelerations_value(X, P, th, 0.7, *geometry, A1, val, V1, h, vmap) == -1
    assert ks.interpolate(X, P, *geometry, ref) == -1
    scale = np.abs(A0).max()  # FMA contraction may differ by an ulp between specialisations
    assert np.abs(A1 - A0).max() <= 1e-15 * scale
    assert np.abs(val - ref).max() <= 1e-13 * np.abs(ref).max()
    # the fused closing kick: V[:, vmap] += h A (up to FMA rounding), other components untouched
    want = V.copy()
    want[:, vmap] += h * A1
    assert np.abs(V1 - want).max() <= 1e-15 * np.abs(want).max()
    others = [c for c in range(V.shape[1]) if c not in vmap]
    assert np.array_equal(V1[:, others], V[:, others])
    # neither values nor kick wanted: A alone
    A2 = np.zeros(X.shape)
    assert ks.accelerations_value(X, P, th, 0.7, *geometry, A2, np.zeros(0),
                                  np.zeros((0, 1)), 0.0, np.zeros(0, dtype=np.int64)) == -1
    assert np.abs(A2 - A0).max() <= 1e-15 * scale
    grid.destroy()


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_vectorised_exponents_equal_the_generic_ones(dim):
    """kernels.midpoint_heat.exponents (2D: flat X and V, vectorised, for V (n, 2) with vmap
    [0, 1] and the slice's V (n, 3) with vmap [0, 2]; the generic loop otherwise) against
    heat_exponents, to an ulp, periodic and wall directions."""
    from hpm_petsc.kernels.midpoint_heat import exponents, heat_exponents
    rng = np.random.default_rng(41 + dim)
    grid, X, V, vmap, _ = _setup(dim, rng)
    heating = ConveyorBelt(Section(dim), grid)
    args = (heating.heat, heating.cool, 0.7, heating.length, heating._iperiodic)
    n = X.shape[0]
    layouts = [(V, vmap)] + ([(V[:, [0, 2]].copy(), np.array([0, 1]))] if dim == 2 else [])
    for VV, vm in layouts:
        want, got = np.zeros(2 * n), np.zeros(2 * n)
        heat_exponents(X, VV, vm, 0.3, *args, want)
        exponents(X, VV, vm, 0.3, *args, got)
        assert np.abs(got - want).max() <= 1e-15 * np.abs(want).max()
    grid.destroy()


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_heating_fused_into_the_deposit_equals_update_then_deposit(dim):
    rng, grid, X, V, vmap, heating, th, now, prev = _heated(dim, 23 + dim)
    geometry = grid.kernel_args()
    size = grid.local.getSize()
    n = X.shape[0]
    m = rng.uniform(0.5, 1.5, n)
    G = heating.exponents(X, V, vmap, 0.05).copy()
    amp, scale = heating.amplitude(0.05, 1.3), 0.37
    # the reference: the substep's update, then the plain deposit of q = mθ·scale
    th_ref, prev_ref = th.copy(), prev.copy()
    from hpm_petsc.kernels.midpoint_heat import heat_update
    assert heat_update(th_ref, G, now, prev_ref, amp) == -1
    ref = np.zeros(size)
    assert generic_kernel_set(dim, 3).deposit(X, m * th_ref * scale, *geometry, ref) == -1
    for ks in (kernel_set(dim, 3), generic_kernel_set(dim, 3)):
        th1, prev1, out = th.copy(), prev.copy(), np.zeros(size)
        assert ks.deposit_heated(X, m, th1, scale, G, now, prev1, amp, *geometry, out,
                                 np.zeros(n)) == -1
        assert np.abs(th1 - th_ref).max() <= 1e-15 * th_ref.max()
        assert np.array_equal(prev1, now)
        assert np.abs(out - ref).max() <= 1e-13 * np.abs(ref).max()
        # no heating: the deposit of mθ·scale, θ and π_prev untouched
        th2, prev2, out2 = th.copy(), prev.copy(), np.zeros(size)
        e = np.zeros(0)
        assert ks.deposit_heated(X, m, th2, scale, e, e, e, 0.0, *geometry, out2,
                                 np.zeros(n)) == -1
        want = np.zeros(size)
        ks.deposit(X, m * th * scale, *geometry, want)
        assert np.array_equal(th2, th) and np.array_equal(prev2, prev)
        assert np.abs(out2 - want).max() <= 1e-13 * np.abs(want).max()
        # P ≤ 0 at particle 5: refused there, nothing written for it
        now3 = now.copy()
        now3[5] = -1.0
        th3, prev3 = th.copy(), prev.copy()
        assert ks.deposit_heated(X, m, th3, scale, G, now3, prev3, amp, *geometry,
                                 np.zeros(size), np.zeros(n)) == 5
        assert th3[5] == th[5] and prev3[5] == prev[5]
    grid.destroy()


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_midpoint_heat_matches_its_definition(dim):
    _, grid, X, V, vmap, heating, th, now, prev = _heated(dim, 7 + dim)
    n = X.shape[0]
    h, t = 0.05, 1.3
    Xm = X - 0.5 * h * V[:, vmap]
    g = []
    for c in (heating.heat, heating.cool):
        dd = Xm - np.asarray(c)
        for a in range(dim):
            if grid.periodic[a]:
                dd[:, a] -= TWO_PI * np.round(dd[:, a] / TWO_PI)
        g.append(np.exp(-np.sum(dd ** 2, axis=1) / (2 * heating.sigma ** 2)))
    inc = h * heating.Q0 * heating.profile(t) * (g[0] - g[1]) / (1.5 * now - 0.5 * prev)
    th_got, prev_got = th.copy(), prev.copy()
    assert heating.midpoint(th_got, X, V, vmap, now, prev_got, h, t) == -1
    assert np.abs(th_got - (th + inc)).max() <= 1e-13 * np.abs(inc).max()
    assert np.array_equal(prev_got, now)
    # an extrapolated π* ≤ 0 is refused at that particle, nothing written for it
    now2 = now.copy()
    now2[5] = -1.0
    th2, prev2 = th.copy(), prev.copy()
    assert heating.midpoint(th2, X, V, vmap, now2, prev2, h, t) == 5
    assert th2[5] == th[5] and prev2[5] == prev[5]
    grid.destroy()


@pytest.mark.serial
def test_midpoint_heating_is_second_order_against_independent_reference(tmp_path):
    """Issue 9, acceptance 2: strong heating (Q0 = 5, T = 4) on the small belt, velocity at
    t = 3.  Reference: Richardson extrapolation (4 S_{Δt/2} − S_Δt)/3 of the exact Strang
    splitting at Δt = 0.01, 0.005 (another scheme; its own error is far below the midpoint
    errors).  Observed orders must lie in [1.8, 2.2], and the midpoint error at Δt = 0.01
    must be below the Strang error at the same Δt."""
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
    assert all(1.8 <= o <= 2.2 for o in orders), (err, orders)
    assert err[2] < np.abs(s1 - ref).max(), (err, np.abs(s1 - ref).max())
