"""The B-spline particle–mesh kernels: partition of unity, adjointness of deposit and gather,
gradient = derivative of the interpolant, and no out-of-bounds access (serial, plain arrays)."""
import numpy as np
import pytest

from hpm_petsc.kernels.particle_mesh import (deposit, drift, gather_gradient, interpolate,
                                             owner_cells)


def geometry(cells, periodic, order, lo=None, hi=None):
    d = len(cells)
    lo = np.zeros(d) if lo is None else np.asarray(lo, float)
    hi = np.ones(d) if hi is None else np.asarray(hi, float)
    cells = np.asarray(cells)
    periodic = np.asarray(periodic, dtype=np.int64)
    nnodes = np.where(periodic, cells, cells + 1).astype(np.int64)
    gs = np.zeros(3, dtype=np.int64)
    gm = np.ones(3, dtype=np.int64)
    for a in range(d):
        gs[a] = -2 if periodic[a] else 0
        gm[a] = nnodes[a] + (4 if periodic[a] else 0)
    inv_h = cells / (hi - lo)
    return (lo, inv_h, order, nnodes, periodic, gs, gm), hi


def wrap_ghosts(local, args):
    """Fold periodic ghost entries of a serial local array onto their owners (like ADD_VALUES)."""
    lo, inv_h, order, nnodes, periodic, gs, gm = args
    arr = local.reshape(gm[2], gm[1], gm[0]).copy()
    out = np.zeros((nnodes[2] if len(nnodes) > 2 else 1, nnodes[1] if len(nnodes) > 1 else 1,
                    nnodes[0]))
    for c in range(gm[2]):
        for b in range(gm[1]):
            for a in range(gm[0]):
                idx = [a + gs[0], b + gs[1], c + gs[2]]
                for q in range(len(nnodes)):
                    idx[q] %= nnodes[q]
                out[idx[2], idx[1], idx[0]] += arr[c, b, a]
    return out


def fill_ghosts(field, args):
    """Serial local array with periodic ghosts from an owned field (z, y, x)."""
    lo, inv_h, order, nnodes, periodic, gs, gm = args
    local = np.zeros(gm[2] * gm[1] * gm[0])
    view = local.reshape(gm[2], gm[1], gm[0])
    shape = field.shape
    for c in range(gm[2]):
        for b in range(gm[1]):
            for a in range(gm[0]):
                ia = (a + gs[0]) % nnodes[0]
                ib = (b + gs[1]) % shape[1] if len(shape) > 1 else 0
                ic = (c + gs[2]) % shape[0] if len(shape) > 2 else 0
                view[c, b, a] = field[(ic, ib, ia)[-len(shape):]] if len(shape) == 3 else \
                    (field[ib, ia] if len(shape) == 2 else field[ia])
    return local


CONFIGS = [
    ([16], [False]), ([16], [True]), ([12, 8], [True, False]), ([6, 5, 7], [True, True, False]),
]


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("cells,periodic", CONFIGS)
def test_partition_of_unity_and_adjointness(cells, periodic, order):
    args, hi = geometry(cells, periodic, order)
    d = len(cells)
    rng = np.random.default_rng(1)
    X = rng.uniform(0.0, 1.0, size=(200, d))
    X[0] = 0.0           # exactly on the lower wall/corner
    X[1] = 1.0 - 1e-12   # just below the upper boundary
    lo, inv_h, _, nnodes, per, gs, gm = args
    local = np.zeros(int(np.prod(gm)))
    q = rng.uniform(0.5, 2.0, size=200)
    assert deposit(X, q, *args, local) == -1
    owned = wrap_ghosts(local, args)
    # Σ_i ψ_i(x) = 1 for every particle ⇒ total deposit = Σ q
    assert owned.sum() == pytest.approx(q.sum(), rel=1e-13)
    # gather of a constant field has zero gradient and unit interpolant
    ones = fill_ghosts(np.ones(tuple(reversed(nnodes))), args)
    val = np.zeros(200)
    grad = np.zeros((200, d))
    assert interpolate(X, ones, *args, val) == -1
    assert np.allclose(val, 1.0, atol=1e-14)
    assert gather_gradient(X, ones, *args, grad) == -1
    assert np.abs(grad).max() < 1e-12
    # adjointness: Σ_i f_i (Σ_k q_k ψ_i(X_k)) = Σ_k q_k f(X_k)
    f = rng.normal(size=tuple(reversed(nnodes)))
    fl = fill_ghosts(f, args)
    assert interpolate(X, fl, *args, val) == -1
    assert np.sum(f * owned) == pytest.approx(np.dot(q, val), rel=1e-12)


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("cells,periodic", CONFIGS)
def test_gradient_is_derivative_of_interpolant(cells, periodic, order):
    args, hi = geometry(cells, periodic, order)
    lo, inv_h, _, nnodes, per, gs, gm = args
    d = len(cells)
    rng = np.random.default_rng(2)
    f = fill_ghosts(rng.normal(size=tuple(reversed(nnodes))), args)
    X = rng.uniform(0.1, 0.9, size=(50, d))
    grad = np.zeros((50, d))
    assert gather_gradient(X, f, *args, grad) == -1
    eps = 1e-6
    for a in range(d):
        Xp, Xm = X.copy(), X.copy()
        Xp[:, a] += eps
        Xm[:, a] -= eps
        vp, vm = np.zeros(50), np.zeros(50)
        interpolate(Xp, f, *args, vp)
        interpolate(Xm, f, *args, vm)
        fd = (vp - vm) / (2 * eps)
        # order 1 is only piecewise smooth: skip points within eps of a node
        ok = np.ones(50, bool)
        if order < 3:
            s = X[:, a] * inv_h[a]
            frac = s - np.floor(s + (0.5 if order == 2 else 0.0))
            ok = np.abs(frac - (0.5 if order == 2 else 0.0) * 0) > 1e-4
            ok &= np.abs(np.abs(frac) - (0.5 if order == 2 else 1.0)) > 1e-4
        assert np.allclose(grad[ok, a], fd[ok], rtol=1e-6, atol=1e-6)


def test_particle_outside_grid_is_reported_not_written():
    args, hi = geometry([8], [False], 3)
    local = np.zeros(int(np.prod(args[-1])))
    X = np.array([[0.5], [1.5], [0.2]])
    assert deposit(X, np.ones(3), *args, local) == 1
    X = np.array([[np.nan]])
    assert deposit(X, np.ones(1), *args, local) == 0
    grad = np.zeros((1, 1))
    assert gather_gradient(np.array([[-0.3]]), local, *args, grad) == 0
    cell = np.zeros((1, 1), dtype=np.int64)
    assert owner_cells(np.array([[1.01]]), args[0], args[1], np.array([8]),
                       np.array([0]), cell) == 0


def test_local_array_smaller_than_stencil_is_reported():
    """A particle whose stencil reaches past this rank's ghost region (a migration bug) must be
    caught by the bounds check, not corrupt memory."""
    lo, inv_h, order, nnodes, per, gs, gm = geometry([16], [False], 3)[0]
    gs = np.array([4, 0, 0])
    gm = np.array([6, 1, 1])  # nodes 4..9 only
    local = np.zeros(6)
    X = np.array([[6.5 / 16], [9.5 / 16]])  # second touches node 11
    assert deposit(X, np.ones(2), lo, inv_h, order, nnodes, per, gs, gm, local) == 1


def test_drift_reflects_and_wraps():
    X = np.array([[0.95, 0.02], [0.05, 0.97]])
    V = np.array([[1.0, -1.0], [-1.0, 1.0]])
    lo, hi, per = np.zeros(2), np.ones(2), np.array([1, 0])
    assert drift(X, V, 0.1, lo, hi, per) == -1
    assert np.allclose(X, [[0.05, 0.08], [0.95, 0.93]])
    assert np.allclose(V, [[1.0, 1.0], [-1.0, -1.0]])
    X = np.array([[0.5, 0.5]])
    assert drift(X, np.array([[0.0, np.inf]]), 0.1, lo, hi, per) == 0
