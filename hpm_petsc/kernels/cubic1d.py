"""Fast paths for cubic B-splines in d = 1 (the hydrostatic column of §3.2.4 and its probes).

Same contract and design as cubic2d.py: the same arguments as particle_mesh.py (−1 or the
first bad particle; `order` accepted and ignored), a particle whose 4 nodes lie inside the
local array without wall folding takes the unrolled path, any other (next to a wall, or
suspect: NaN/inf never passes the range test) goes through the generic per-particle code,
which folds and bounds-checks; unsigned indices on the fast path, FMA contraction only.

The generic kernels cost 160 ns per particle for a deposit and a gather in d = 1 (the
per-particle stencil call, the three nested loops over run-time bounds); these 10.9 ns
(scripts/bench_kernels.py, 8192 particles on 2048 cells), which leaves the column runs' time
per step to the Python step and not the kernels (docs/benchmarks.md).
"""
import numba
import numpy as np

from .bspline import cubic_dweights as _dw
from .bspline import cubic_weights as _w
from .cubic2d import FAST, U, _check_size, _fast_range, _first
from .particle_mesh import _particle_stencil, _wants_kick


@numba.njit(cache=True, fastmath=FAST)
def deposit(X, q, lo, inv_h, order, nnodes, periodic, gs, gm, out):
    """out[i] += Σ_k q_k ψ_i(X_k) (cubic, d = 1).  The midpoint heating's deposit_heated is
    this composed with heat_update (kernels/__init__.py): in d = 1 the second pass over θ is
    cheap, and it keeps one copy of the θ update."""
    n = X.shape[0]
    _check_size(out, gm)
    az, bz = _fast_range(nnodes[0], periodic[0], gs[0], gm[0])
    oz = 1 + gs[0]
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    for k in range(n):
        qk = q[k]
        s = (X[k, 0] - lo[0]) * inv_h[0]
        if s >= az and s < bz:
            z0, z1, z2, z3 = _w(s - np.floor(s))
            r = _first(s, oz)
            out[r] += qk * z0
            out[r + U(1)] += qk * z1
            out[r + U(2)] += qk * z2
            out[r + U(3)] += qk * z3
        else:
            if not _particle_stencil(X[k], 1, lo, inv_h, 3, nnodes, periodic, gs, gm, w, dw, loc):
                return k
            for a in range(4):
                out[loc[0, a]] += qk * w[0, a]
    return -1


@numba.njit(cache=True, fastmath=FAST)
def accelerations_value(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A,
                        val, V, h, vmap):
    """A_k = −θ_k Σ_i field_i ψ_i′(X_k) − g (the gather (3.9) fused with the θ factor, d = 1),
    val[k] = Σ_i field_i ψ_i(X_k) when val has n entries, and with V of n rows the closing
    kick V[k, vmap[0]] += h·A_k in the same pass (no finiteness check: the next drift has it)."""
    n = X.shape[0]
    want = val.shape[0] == n
    kick = _wants_kick(V, vmap, n, X.shape[1])
    _check_size(field, gm)
    az, bz = _fast_range(nnodes[0], periodic[0], gs[0], gm[0])
    oz = 1 + gs[0]
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    for k in range(n):
        s = (X[k, 0] - lo[0]) * inv_h[0]
        gz = 0.0
        v = 0.0
        if s >= az and s < bz:
            t = s - np.floor(s)
            z0, z1, z2, z3 = _w(t)
            d0, d1, d2, d3 = _dw(t)
            r = _first(s, oz)
            f0 = field[r]
            f1 = field[r + U(1)]
            f2 = field[r + U(2)]
            f3 = field[r + U(3)]
            gz = f0 * d0 + f1 * d1 + f2 * d2 + f3 * d3
            v = f0 * z0 + f1 * z1 + f2 * z2 + f3 * z3
        else:
            if not _particle_stencil(X[k], 1, lo, inv_h, 3, nnodes, periodic, gs, gm, w, dw, loc):
                return k
            for a in range(4):
                f = field[loc[0, a]]
                gz += f * dw[0, a]
                v += f * w[0, a]
        a0 = -theta[k] * gz * inv_h[0] - g
        A[k, 0] = a0
        if want:
            val[k] = v
        if kick:
            V[k, vmap[0]] += h * a0
    return -1


@numba.njit(cache=True)
def accelerations(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A):
    """A_k = −θ_k Σ_i field_i ψ_i′(X_k) − g (accelerations_value without the values)."""
    return accelerations_value(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm,
                               A, np.zeros(0), np.zeros((0, 1)), 0.0,
                               np.zeros(0, dtype=np.int64))


@numba.njit(cache=True)
def interpolate(X, field, lo, inv_h, order, nnodes, periodic, gs, gm, val):
    """val[k] = Σ_i field_i ψ_i(X_k) (cubic, d = 1): accelerations_value's values (the
    derivative sums it forms too cost ~4 flops a particle; not a hot path)."""
    n = X.shape[0]
    return accelerations_value(X, field, np.zeros(n), 0.0, lo, inv_h, order, nnodes, periodic,
                               gs, gm, np.empty((n, 1)), val, np.zeros((0, 1)), 0.0,
                               np.zeros(0, dtype=np.int64))
