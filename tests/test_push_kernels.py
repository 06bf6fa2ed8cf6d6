"""Push kernels (hpm_petsc.kernels.push): kick/drift/kick–drift against particle_mesh, the
2.5D velocity map, walls, wrapping and blow-up reports; the exact f-plane gyration and
Scovel's splitting kick/gyrate/kick; the β-plane K-symplectic drift.  Plain numpy, no PETSc,
no rank dependence (every rank runs the same deterministic checks under mpiexec).

Symplectic form convention used below (unit mass, state z = (x, y, z, u, v, w)):
    ω = Σ_a du_a ∧ dx_a + f(y) dx ∧ dy,   ω(ξ, η) = ξᵀ Ω η,
    Ω = [[F, −I], [I, 0]],  F = [[0, f, 0], [−f, 0, 0], [0, 0, 0]]
(so Ω[u, x] = 1, Ω[x, u] = −1, Ω[x, y] = f, Ω[y, x] = −f).  This is d(v + A) ∧ dX with
A = (f/2) k×X (f-plane) or A = (−F(y), 0, 0) (β-plane), curl A = f k, the form of
dv/dt = −f k×v.  A map z → z' is symplectic iff Jᵀ Ω(z') J = Ω(z), J = ∂z'/∂z.
The form as printed in §3.2.2, Σ dv∧dX + (f/2) Σ dX∧(k×dX), equals Σ dv∧dX − f dx∧dy: the
opposite sign of the f term; `test_scovel_symplectic` checks that it is NOT preserved.
"""
import math

import numpy as np
import pytest

from hpm_petsc.kernels import particle_mesh as pm
from hpm_petsc.kernels.push import (beta_drift, drift, f_effective_scovel, gyrate_drift,
                                    inertial_frequency_beta_split, inertial_frequency_scovel,
                                    kick, kick_drift)

I64 = np.int64


def box(d, L, periodic):
    lo = -0.5 * L * np.ones(d)
    hi = 0.5 * L * np.ones(d)
    return lo, hi, np.asarray(periodic, dtype=I64)


# ---------------------------------------------------------------------------------------
# smooth test potentials, plain numpy
# ---------------------------------------------------------------------------------------
def phi(X):
    """Φ = cos x cos y (+ 0.5 cos z in 3D); for d = 2 (2.5D slice: x, z) Φ = cos x cos z."""
    d = X.shape[1]
    if d == 3:
        return np.cos(X[:, 0]) * np.cos(X[:, 1]) + 0.5 * np.cos(X[:, 2])
    return np.cos(X[:, 0]) * np.cos(X[:, 1])


def accel(X):
    """A = −∇Φ (shape (n, d))."""
    d = X.shape[1]
    A = np.empty_like(X)
    A[:, 0] = np.sin(X[:, 0]) * np.cos(X[:, 1])
    A[:, 1] = np.cos(X[:, 0]) * np.sin(X[:, 1])
    if d == 3:
        A[:, 2] = 0.5 * np.sin(X[:, 2])
    return A


def scovel_step(X, V, dt, f, lo, hi, per, vmap, force=accel):
    assert kick(V, force(X), 0.5 * dt, vmap) == -1
    assert gyrate_drift(X, V, dt, f, lo, hi, per, vmap) == -1
    assert kick(V, force(X), 0.5 * dt, vmap) == -1


def beta_step(X, V, dt, f0, beta, y0, lo, hi, per, force=accel):
    vmap = np.arange(3, dtype=I64)
    assert kick(V, force(X), 0.5 * dt, vmap) == -1
    assert beta_drift(X, V, dt, f0, beta, y0, lo, hi, per) == -1
    assert kick(V, force(X), 0.5 * dt, vmap) == -1


def omega(f):
    O = np.zeros((6, 6))
    O[3:, :3] = np.eye(3)
    O[:3, 3:] = -np.eye(3)
    O[0, 1] = f
    O[1, 0] = -f
    return O


def jacobian(step, z0, eps=1e-5):
    """Central-difference Jacobian of z → step(z) (z = (x, y, z, u, v, w))."""
    J = np.empty((6, 6))
    for j in range(6):
        zp = z0.copy()
        zm = z0.copy()
        zp[j] += eps
        zm[j] -= eps
        J[:, j] = (step(zp) - step(zm)) / (2 * eps)
    return J


# ---------------------------------------------------------------------------------------
# kick / drift / kick_drift
# ---------------------------------------------------------------------------------------
CONFIGS = [([1], [0]), ([1], [1]), ([1, 1], [1, 0]), ([1, 1, 1], [1, 1, 0]),
           ([1, 1, 1], [0, 0, 0])]


@pytest.mark.parametrize("Ls,per", CONFIGS)
def test_matches_particle_mesh(Ls, per):
    d = len(Ls)
    rng = np.random.default_rng(7 + d)
    lo = -0.3 * np.ones(d)
    hi = lo + np.array(Ls, float) * 1.7
    per = np.asarray(per, dtype=I64)
    n = 400
    X0 = lo + (hi - lo) * rng.random((n, d))
    V0 = rng.uniform(-2.4, 2.4, size=(n, d))  # dt (V + h A) stays below one length
    A = rng.uniform(-1, 1, size=(n, d))
    X0[0] = lo  # exactly on the lower corner
    V0[0] = -1e-17
    vmap = np.arange(d, dtype=I64)
    h, dt = 0.13, 0.6
    # kick
    Va, Vb = V0.copy(), V0.copy()
    pm.kick(Va, A, h)
    assert kick(Vb, A, h, vmap) == -1
    assert np.array_equal(Va, Vb)
    # drift
    Xa, Xb, Va, Vb = X0.copy(), X0.copy(), V0.copy(), V0.copy()
    assert pm.drift(Xa, Va, dt, lo, hi, per) == -1
    assert drift(Xb, Vb, dt, lo, hi, per, vmap) == -1
    assert np.array_equal(Xa, Xb) and np.array_equal(Va, Vb)
    # the configuration really wraps and reflects
    raw = X0 + dt * V0
    out = (raw < lo) | (raw >= hi)
    assert out.sum(axis=0).min() > 20
    if (per == 0).any():
        assert (np.sign(Vb) != np.sign(V0))[:, per == 0].sum() > 20
    assert np.all((Xb >= lo) & (Xb <= hi)) and np.all(Xb[:, per == 1] < hi[per == 1])
    # kick_drift
    Xa, Xb, Va, Vb = X0.copy(), X0.copy(), V0.copy(), V0.copy()
    assert pm.kick_drift(Xa, Va, A, h, dt, lo, hi, per) == -1
    assert kick_drift(Xb, Vb, A, h, dt, lo, hi, per, vmap) == -1
    assert np.array_equal(Xa, Xb) and np.array_equal(Va, Vb)


def test_slice_vmap_leaves_v_untouched():
    rng = np.random.default_rng(3)
    lo, hi, per = np.array([0.0, 0.0]), np.array([2.0, 1.0]), np.array([1, 0], dtype=I64)
    vmap = np.array([0, 2], dtype=I64)
    n = 300
    X0 = lo + (hi - lo) * rng.random((n, 2))
    V0 = rng.uniform(-2, 2, size=(n, 3))
    A = rng.uniform(-1, 1, size=(n, 2))
    h, dt = 0.2, 0.4
    for which in ("kick", "drift", "kick_drift"):
        X, V = X0.copy(), V0.copy()
        Xr, Vr = X0.copy(), V0[:, [0, 2]].copy()
        if which == "kick":
            assert kick(V, A, h, vmap) == -1
            pm.kick(Vr, A, h)
        elif which == "drift":
            assert drift(X, V, dt, lo, hi, per, vmap) == -1
            assert pm.drift(Xr, Vr, dt, lo, hi, per) == -1
        else:
            assert kick_drift(X, V, A, h, dt, lo, hi, per, vmap) == -1
            assert pm.kick_drift(Xr, Vr, A, h, dt, lo, hi, per) == -1
        assert np.array_equal(V[:, 1], V0[:, 1]), which
        assert np.array_equal(V[:, [0, 2]], Vr), which
        assert np.array_equal(X, Xr), which
        moved, before = (X, X0) if which == "drift" else (V[:, [0, 2]], V0[:, [0, 2]])
        assert not np.array_equal(moved, before), which  # the kernel did something


def test_wall_reflection_and_wrap():
    lo, hi = np.array([0.0, 0.0]), np.array([1.0, 1.0])
    per = np.array([1, 0], dtype=I64)  # x periodic, z walls
    vmap = np.arange(2, dtype=I64)
    X = np.array([[0.95, 0.95], [0.05, 0.05], [0.5, 0.5]])
    V = np.array([[0.1, 0.1], [-0.1, -0.1], [0.3, -0.2]])
    assert drift(X, V, 1.0, lo, hi, per, vmap) == -1
    assert np.allclose(X, [[0.05, 0.95], [0.95, 0.05], [0.8, 0.3]], atol=1e-15, rtol=0)
    assert np.array_equal(V, [[0.1, -0.1], [-0.1, 0.1], [0.3, -0.2]])
    # exactly on the periodic end maps to lo
    X = np.array([[0.75, 0.5]])
    V = np.array([[0.25, 0.0]])
    assert drift(X, V, 1.0, lo, hi, per, vmap) == -1
    assert X[0, 0] == 0.0
    # the same through gyrate_drift's vertical (exact) fold and the 2.5D vmap
    X = np.array([[0.5, 0.95]])
    V = np.array([[0.0, 0.0, 0.1]])
    assert gyrate_drift(X, V, 1.0, 0.0, lo, hi, per, np.array([0, 2], dtype=I64)) == -1
    assert abs(X[0, 1] - 0.95) < 1e-15 and V[0, 2] == -0.1


@pytest.mark.parametrize("kernel", ["kick", "drift", "kick_drift", "gyrate_drift",
                                    "beta_drift"])
def test_blowup_index(kernel):
    d = 3
    lo, hi, per = box(d, 2.0, [1, 0, 0])
    vmap = np.arange(d, dtype=I64)
    n = 8
    X = np.zeros((n, d))
    V = np.full((n, d), 0.1)
    A = np.zeros((n, d))

    def run(X, V, A, dt=1.0):
        if kernel == "kick":
            return kick(V, A, dt, vmap)
        if kernel == "drift":
            return drift(X, V, dt, lo, hi, per, vmap)
        if kernel == "kick_drift":
            return kick_drift(X, V, A, 0.0, dt, lo, hi, per, vmap)
        if kernel == "gyrate_drift":
            return gyrate_drift(X, V, dt, 0.3, lo, hi, per, vmap)
        return beta_drift(X, V, dt, 0.3, 0.1, 0.0, lo, hi, per)

    assert run(X.copy(), V.copy(), A.copy()) == -1
    Xb, Vb, Ab = X.copy(), V.copy(), A.copy()
    if kernel == "kick":
        Ab[2, 1] = np.nan
        Ab[5, 0] = np.inf
    else:
        Vb[2, 1] = np.nan
        # a step of one domain length (gyrate: |dx| = dt|V| sin θ/θ + ..., a bit shorter)
        Vb[5, 0] = 2.0 if kernel in ("drift", "kick_drift") else 2.2
    Vkeep = Vb[2].copy()
    assert run(Xb, Vb, Ab) == 2
    assert np.array_equal(Vb[2], Vkeep, equal_nan=True)  # nothing written for particle 2
    Vb[2, 1] = 0.1
    Ab[2, 1] = 0.0
    assert run(Xb, Vb, Ab) == 5
    if kernel != "kick":
        Vb[5, 0] = 1.9
        assert run(Xb, Vb, Ab) == -1
        # a non-finite position, and a particle outside the walls
        Xb = X.copy()
        Vb = V.copy()
        Xb[6, 2] = np.nan
        assert run(Xb, Vb, Ab) == 6
        Xb[6, 2] = 3.5  # outside the walls (|z| ≤ 1) by more than a fold can hide
        Vb[:] = 0.0
        assert run(Xb, Vb, Ab) == 6
        Xb[6, 2] = 0.0
        Xb[7, 0] = np.inf
        assert run(Xb, Vb, Ab) == 7


def test_shape_checks():
    X = np.zeros((4, 2))
    V = np.zeros((4, 3))
    lo, hi, per = box(2, 1.0, [1, 0])
    with pytest.raises(ValueError):
        kick(V, np.zeros((4, 3)), 0.1, np.array([0, 2], dtype=I64))
    with pytest.raises(ValueError):
        kick(V, np.zeros((4, 2)), 0.1, np.array([0, 3], dtype=I64))
    with pytest.raises(ValueError):
        drift(X, V, 0.1, lo, hi, per, np.array([0, 1, 2], dtype=I64))
    with pytest.raises(ValueError):
        drift(X, V[:3], 0.1, lo, hi, per, np.array([0, 2], dtype=I64))
    with pytest.raises(ValueError):
        gyrate_drift(X, np.ascontiguousarray(V[:, :2]), 0.1, 1.0, lo, hi, per,
                     np.array([0, 1], dtype=I64))
    with pytest.raises(ValueError):
        beta_drift(X, V, 0.1, 1.0, 0.1, 0.0, lo, hi, per)


# ---------------------------------------------------------------------------------------
# f-plane: gyrate_drift and Scovel's splitting
# ---------------------------------------------------------------------------------------
def test_gyration_exact_frequency_and_circle():
    f, dt, N = 1.7, 0.05, 5000
    lo, hi, per = box(3, 2000.0, [1, 1, 0])
    vmap = np.arange(3, dtype=I64)
    X = np.array([[0.3, -0.2, 0.1]])
    V = np.array([[0.8, -0.5, 0.3]])
    V0 = complex(V[0, 0], V[0, 1])
    Zc = complex(X[0, 0], X[0, 1]) - 1j * V0 / f
    R = abs(V0) / f
    phase = 0.0
    rad_err = speed_err = 0.0
    for _ in range(N):
        Vold = complex(V[0, 0], V[0, 1])
        assert gyrate_drift(X, V, dt, f, lo, hi, per, vmap) == -1
        Vn = complex(V[0, 0], V[0, 1])
        phase += np.angle(Vn / Vold)
        speed_err = max(speed_err, abs(abs(Vn) - abs(V0)) / abs(V0))
        rad_err = max(rad_err, abs(abs(complex(X[0, 0], X[0, 1]) - Zc) - R) / R)
    assert abs(phase - (-f * N * dt)) / (f * N * dt) < 1e-12
    assert abs(Vn - V0 * np.exp(-1j * f * N * dt)) / abs(V0) < 1e-12
    assert speed_err < N * 2.2e-16  # round-off: cos²θ + sin²θ = 1 to an ulp per step
    assert rad_err < 1e-12
    assert abs(X[0, 2] - (0.1 + N * dt * 0.3)) < 1e-11 and V[0, 2] == 0.3
    assert inertial_frequency_scovel(f, dt) == f


@pytest.mark.parametrize("slice25", [False, True])
def test_gyration_reversible(slice25):
    rng = np.random.default_rng(11)
    d = 2 if slice25 else 3
    vmap = np.array([0, 2] if slice25 else [0, 1, 2], dtype=I64)
    lo, hi, per = box(d, 200.0, [1] * (d - 1) + [0])
    n = 50
    X0 = rng.uniform(-3, 3, size=(n, d))
    X0[:, -1] = hi[-1] - rng.uniform(0, 0.3, size=n)  # some cross the top wall
    V0 = rng.normal(size=(n, 3))
    dt, f = 0.37, 1.3
    # the bare drift
    X, V = X0.copy(), V0.copy()
    assert gyrate_drift(X, V, dt, f, lo, hi, per, vmap) == -1
    assert (V[:, 2] * V0[:, 2] < 0).sum() > 5  # reflections happened
    assert gyrate_drift(X, V, -dt, f, lo, hi, per, vmap) == -1
    assert np.abs(X - X0).max() < 1e-13 and np.abs(V - V0).max() < 1e-13
    # the full kick/gyrate/kick step (force away from the walls' influence is smooth)
    X, V = X0.copy(), V0.copy()
    for _ in range(5):
        scovel_step(X, V, dt, f, lo, hi, per, vmap)
    assert np.abs(X - X0).max() > 0.5
    for _ in range(5):
        scovel_step(X, V, -dt, f, lo, hi, per, vmap)
    assert np.abs(X - X0).max() < 1e-13 and np.abs(V - V0).max() < 1e-13


def test_slice_invariant_M():
    """2.5D: v̇ = −f u = −f ẋ ⇒ M = v + f x is conserved by gyrate_drift, and by the kicks
    (which never touch v), with x tracked unwrapped (a big box)."""
    rng = np.random.default_rng(5)
    f, dt, N = 1.3, 0.1, 2000
    lo, hi, per = box(2, 1e4, [1, 0])
    vmap = np.array([0, 2], dtype=I64)
    n = 20
    X = rng.uniform(-2, 2, size=(n, 2))
    V = rng.normal(size=(n, 3))
    M0 = V[:, 1] + f * X[:, 0]
    err = 0.0
    for _ in range(N):
        scovel_step(X, V, dt, f, lo, hi, per, vmap)
        err = max(err, np.abs(V[:, 1] + f * X[:, 0] - M0).max())
    assert err < 1e-12
    assert np.abs(X[:, 0]).max() < 0.5 * hi[0]  # nothing wrapped
    # the map is nontrivial: v itself varies by O(1)
    assert np.abs(V[:, 1] - (M0 - f * X[:, 0])).max() < 1e-12
    assert np.ptp(V[:, 1]) > 0.5


@pytest.mark.parametrize("slice25", [False, True])
def test_scovel_geostrophic_balance(slice25):
    f, dt, N = 1.0, 0.3, 400
    d = 2 if slice25 else 3
    vmap = np.array([0, 2] if slice25 else [0, 1, 2], dtype=I64)
    lo, hi, per = box(d, 1e4, [1] * d)
    a = complex(0.4, 0.0 if slice25 else -0.7)
    A = np.zeros((1, d))
    A[0, 0] = a.real
    if not slice25:
        A[0, 1] = a.imag

    def run(Vstar):
        X = np.zeros((1, d))
        V = np.array([[Vstar.real, Vstar.imag, 0.0]])
        dev = 0.0
        for _ in range(N):
            assert kick(V, A, 0.5 * dt, vmap) == -1
            assert gyrate_drift(X, V, dt, f, lo, hi, per, vmap) == -1
            assert kick(V, A, 0.5 * dt, vmap) == -1
            dev = max(dev, abs(complex(V[0, 0], V[0, 1]) - Vstar) / abs(Vstar))
        return dev

    feff = f_effective_scovel(f, dt)
    assert abs(feff - 2 / dt * math.tan(f * dt / 2)) == 0 and feff > f
    dev_star = run(-1j * a / feff)
    dev_cont = run(-1j * a / f)
    # the discrete balance is a fixed point; the continuous one circles it at
    # |V − V*| = |a| |1/f − 1/f_eff|, so max |V − V0| = 2 (1 − f/f_eff) ≈ (f dt)²/6
    assert dev_star < 1e-13
    pred = 2 * (1 - f / feff)
    assert abs(dev_cont - pred) / pred < 1e-3
    assert dev_cont > 0.5 * (f * dt) ** 2 / 6


def test_scovel_symplectic():
    f, dt, nsteps = 1.3, 0.2, 5
    lo, hi, per = box(3, 80.0, [1, 1, 0])
    vmap = np.arange(3, dtype=I64)

    def step(z):
        X = z[:3].reshape(1, 3).copy()
        V = z[3:].reshape(1, 3).copy()
        for _ in range(nsteps):
            scovel_step(X, V, dt, f, lo, hi, per, vmap)
        return np.concatenate([X[0], V[0]])

    z0 = np.array([0.4, -0.7, 0.9, 0.5, 0.3, -0.6])
    J = jacobian(step, z0)
    O = omega(f)
    err = np.abs(J.T @ O @ J - O).max()
    assert err < 1e-8
    assert np.abs(J - np.eye(6)).max() > 0.5  # a nontrivial map
    # the form with the sign of the f term as printed in §3.2.2 is not preserved
    Op = omega(-f)
    assert np.abs(J.T @ Op @ J - Op).max() > 0.1
    # nor is the canonical form (no f term)
    O0 = omega(0.0)
    assert np.abs(J.T @ O0 @ J - O0).max() > 0.1


def test_scovel_energy_second_order():
    f, T = 1.0, 60.0
    lo, hi, per = box(3, 80.0, [1, 1, 0])
    vmap = np.arange(3, dtype=I64)
    X0 = np.array([[0.3, math.pi - 0.2, math.pi + 0.4]])
    V0 = np.array([[0.3, -0.2, 0.1]])

    def energy(X, V):
        return 0.5 * (V ** 2).sum() + phi(X).sum()

    errs = {}
    for dt in (0.1, 0.05, 0.025):
        X, V = X0.copy(), V0.copy()
        E0 = energy(X, V)
        e = []
        for _ in range(int(round(T / dt))):
            scovel_step(X, V, dt, f, lo, hi, per, vmap)
            e.append(energy(X, V) - E0)
        e = np.abs(np.array(e))
        q = len(e) // 4
        # bounded: no growth from the first to the last quarter
        assert e[-q:].max() < 1.5 * e[:q].max(), dt
        errs[dt] = e.max()
    r1 = errs[0.1] / errs[0.05]
    r2 = errs[0.05] / errs[0.025]
    assert 3.6 < r1 < 4.4 and 3.6 < r2 < 4.4, (r1, r2)
    assert errs[0.1] < 1e-2


# ---------------------------------------------------------------------------------------
# β-plane drift
# ---------------------------------------------------------------------------------------
def test_beta_split_inertial_frequency():
    f0, dt, N = 1.0, 0.5, 20000
    lo, hi, per = box(3, 1000.0, [1, 1, 0])
    X = np.zeros((1, 3))
    V = np.array([[0.6, 0.2, 0.0]])
    phase = 0.0
    for _ in range(N):
        Vold = complex(V[0, 0], V[0, 1])
        assert beta_drift(X, V, dt, f0, 0.0, 0.0, lo, hi, per) == -1
        phase += np.angle(complex(V[0, 0], V[0, 1]) / Vold)
    w_meas = -phase / (N * dt)
    w_pred = inertial_frequency_beta_split(f0, dt)
    assert abs(w_pred - 2 / dt * math.asin(f0 * dt / 2)) == 0
    assert abs(w_meas - w_pred) / w_pred < 1e-4
    assert abs(w_meas - f0) / f0 > 5e-3  # and it is not f0
    # the velocity map's trace: 2 (1 − 2a²), a = f0 dt/2
    M = np.empty((2, 2))
    for j in range(2):
        X = np.zeros((1, 3))
        V = np.zeros((1, 3))
        V[0, j] = 1.0
        assert beta_drift(X, V, dt, f0, 0.0, 0.0, lo, hi, per) == -1
        M[:, j] = V[0, :2]
    a = f0 * dt / 2
    assert abs(np.trace(M) - 2 * (1 - 2 * a * a)) < 1e-14
    assert abs(np.linalg.det(M) - 1) < 1e-14
    with pytest.raises(ValueError):
        inertial_frequency_beta_split(1.0, 2.5)


def F_beta(y, f0, beta, y0):
    return f0 * (y - y0) + 0.5 * beta * (y - y0) ** 2


def test_beta_px_conserved_and_reversible():
    rng = np.random.default_rng(2)
    f0, beta, y0, dt, N = 1.0, 0.8, 0.3, 0.1, 1000
    lo, hi, per = box(3, 200.0, [1, 0, 0])
    n = 10
    X0 = rng.uniform(-1, 1, size=(n, 3))
    V0 = rng.normal(size=(n, 3))
    X, V = X0.copy(), V0.copy()
    px0 = V[:, 0] - F_beta(X[:, 1], f0, beta, y0)
    err = 0.0
    for _ in range(N):
        assert beta_drift(X, V, dt, f0, beta, y0, lo, hi, per) == -1
        err = max(err, np.abs(V[:, 0] - F_beta(X[:, 1], f0, beta, y0) - px0).max())
    assert err < 1e-12
    assert np.abs(V[:, 0] - V0[:, 0]).max() > 0.3  # u itself changes
    for _ in range(N):
        assert beta_drift(X, V, -dt, f0, beta, y0, lo, hi, per) == -1
    assert np.abs(X - X0).max() < 1e-11 and np.abs(V - V0).max() < 1e-11
    # one step forward and back: round-off
    X, V = X0.copy(), V0.copy()
    assert beta_drift(X, V, dt, f0, beta, y0, lo, hi, per) == -1
    assert beta_drift(X, V, -dt, f0, beta, y0, lo, hi, per) == -1
    assert np.abs(X - X0).max() < 1e-14 and np.abs(V - V0).max() < 1e-14
    # kick/beta_drift/kick with a force
    X, V = X0.copy(), V0.copy()
    for _ in range(5):
        beta_step(X, V, 0.3, f0, beta, y0, lo, hi, per)
    for _ in range(5):
        beta_step(X, V, -0.3, f0, beta, y0, lo, hi, per)
    assert np.abs(X - X0).max() < 1e-13 and np.abs(V - V0).max() < 1e-13


def test_beta_symplectic():
    f0, beta, y0, dt, nsteps = 1.0, 1.0, 0.2, 0.2, 5
    lo, hi, per = box(3, 80.0, [1, 0, 0])

    def step(z):
        X = z[:3].reshape(1, 3).copy()
        V = z[3:].reshape(1, 3).copy()
        for _ in range(nsteps):
            beta_step(X, V, dt, f0, beta, y0, lo, hi, per)
        return np.concatenate([X[0], V[0]])

    z0 = np.array([0.4, -0.7, 0.9, 0.5, 0.6, -0.6])
    z1 = step(z0)
    J = jacobian(step, z0)
    fy = lambda y: f0 + beta * (y - y0)  # noqa: E731
    err = np.abs(J.T @ omega(fy(z1[1])) @ J - omega(fy(z0[1]))).max()
    assert err < 1e-8
    assert abs(fy(z1[1]) - fy(z0[1])) > 0.1
    # f frozen at the start point, or the printed sign, is not preserved
    assert np.abs(J.T @ omega(fy(z0[1])) @ J - omega(fy(z0[1]))).max() > 0.05
    assert np.abs(J.T @ omega(-fy(z1[1])) @ J - omega(-fy(z0[1]))).max() > 0.1


def test_beta_y_wall_reflection():
    f0, beta, y0, dt, N = 0.5, 0.4, 1.0, 0.05, 4000
    lo = np.array([-50.0, 0.0, -50.0])
    hi = np.array([50.0, 2.0, 50.0])
    per = np.array([1, 0, 0], dtype=I64)
    X = np.array([[0.0, 1.0, 0.0], [3.0, 0.2, 1.0]])
    V = np.array([[0.1, 3.0, 0.0], [-0.4, -2.5, 0.2]])
    px0 = V[:, 0] - F_beta(X[:, 1], f0, beta, y0)
    flips = 0
    ymin, ymax, err = 2.0, 0.0, 0.0
    for _ in range(N):
        vold = V[:, 1].copy()
        yold = X[:, 1].copy()
        assert beta_drift(X, V, dt, f0, beta, y0, lo, hi, per) == -1
        raw = yold + dt * vold
        flips += int(((raw < lo[1]) | (raw > hi[1])).sum())
        ymin, ymax = min(ymin, X[:, 1].min()), max(ymax, X[:, 1].max())
        err = max(err, np.abs(V[:, 0] - F_beta(X[:, 1], f0, beta, y0) - px0).max())
    assert flips > 100
    assert 0.0 <= ymin < 0.05 and 1.95 < ymax <= 2.0
    assert err < 1e-12


def test_beta_x_wall_reflection_exact():
    """At β = 0 with x walls and y periodic, M = v + f0 x is conserved by the exact dynamics
    through an elastic x reflection (x continuous, v unchanged); the X-flow keeps it
    exactly because it updates v with the actual (folded) displacement."""
    f0, dt, N = 0.7, 0.1, 3000
    lo = np.array([0.0, -50.0, -50.0])
    hi = np.array([1.0, 50.0, 50.0])
    per = np.array([0, 1, 0], dtype=I64)
    X = np.array([[0.5, 0.0, 0.0], [0.1, 1.0, 2.0]])
    V = np.array([[2.0, 0.3, 0.0], [-3.0, -0.2, 0.1]])
    M0 = V[:, 1] + f0 * X[:, 0]
    flips, err = 0, 0.0
    for _ in range(N):
        raw = X[:, 0] + 0.5 * dt * V[:, 0]  # the first X substep, unfolded
        flips += int(((raw < lo[0]) | (raw > hi[0])).sum())
        assert beta_drift(X, V, dt, f0, 0.0, 0.0, lo, hi, per) == -1
        err = max(err, np.abs(V[:, 1] + f0 * X[:, 0] - M0).max())
        assert np.all((X[:, 0] >= lo[0]) & (X[:, 0] <= hi[0]))
    assert flips > 100
    assert err < 1e-12
