"""Fast paths for the paper's configuration: cubic B-splines in d = 2 (the vertical slice).

Same contract as particle_mesh.py (same arguments, −1 or the first bad particle; `order` is
accepted for a uniform signature and ignored: these kernels are cubic).  A particle whose
4×4 stencil lies inside the local array without wall folding takes the unrolled path; any
other (near a wall, or suspect) goes through the generic per-particle code, which folds and
bounds-checks.  The unrolled loops are compiled with FMA contraction only (never the full
fastmath, which would assume no NaN/inf and break the checks).
"""
import numba
import numpy as np

from .bspline import cubic_dweights as _dw
from .bspline import cubic_weights as _w
from .particle_mesh import _particle_stencil, _wants_kick

FAST = {"contract", "nsz"}  # FMA contraction; NaN/inf semantics kept
_BIG = 1e15  # |s| below this: floor(s) is exact and the int conversion cannot overflow


@numba.njit(inline="always", cache=True)
def _fast_base(s, nn, per, gs, gm):
    """Local index of the first of 4 nodes, or −1 if the slow path is needed."""
    if not (s > -_BIG and s < _BIG):  # also NaN / inf
        return -1
    j = int(np.floor(s))
    first = j - 1
    if per == 0 and (first < 0 or first + 3 > nn - 1 or s > nn - 1):
        return -1
    loc = first - gs
    if loc < 0 or loc + 3 >= gm:
        return -1
    return loc


@numba.njit(inline="always", cache=True)
def _locate(X, k, lo, inv_h, nnodes, periodic, gs, gm):
    """Grid coordinates of particle k and the fast-path bases (−1: take the slow path)."""
    sx = (X[k, 0] - lo[0]) * inv_h[0]
    sz = (X[k, 1] - lo[1]) * inv_h[1]
    return (sx, sz, _fast_base(sx, nnodes[0], periodic[0], gs[0], gm[0]),
            _fast_base(sz, nnodes[1], periodic[1], gs[1], gm[1]))


@numba.njit(cache=True, fastmath=FAST)
def deposit(X, q, lo, inv_h, order, nnodes, periodic, gs, gm, out):
    """out[i] += Σ_k q_k ψ_i(X_k) (cubic, d = 2)."""
    n = X.shape[0]
    nx = gm[0]
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    for k in range(n):
        sx, sz, bx, bz = _locate(X, k, lo, inv_h, nnodes, periodic, gs, gm)
        qk = q[k]
        if bx >= 0 and bz >= 0:
            x0, x1, x2, x3 = _w(sx - np.floor(sx))
            z0, z1, z2, z3 = _w(sz - np.floor(sz))
            r = bz * nx + bx
            for zw in (z0, z1, z2, z3):
                c = qk * zw
                out[r] += c * x0
                out[r + 1] += c * x1
                out[r + 2] += c * x2
                out[r + 3] += c * x3
                r += nx
        else:
            if not _particle_stencil(X[k], 2, lo, inv_h, 3, nnodes, periodic, gs, gm, w, dw, loc):
                return k
            for b in range(4):
                c = qk * w[1, b]
                row = loc[1, b] * nx
                for a in range(4):
                    out[row + loc[0, a]] += c * w[0, a]
    return -1


@numba.njit(cache=True, fastmath=FAST)
def accelerations_value(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A,
                        val, V, h, vmap):
    """A_k = −θ_k Σ_i field_i ∇ψ_i(X_k) − g ẑ  (gather (3.9) fused with the θ factor), and
    val[k] = Σ_i field_i ψ_i(X_k) when val has n entries (the same row sums: 4 FMAs more).
    With V of n rows also the closing kick V[k, vmap[a]] += h·A[k, a] in the same pass (the
    Störmer–Verlet step's last stage; no finiteness check: the next drift has it)."""
    n = X.shape[0]
    want = val.shape[0] == n
    kick = _wants_kick(V, vmap, n, X.shape[1])
    nx = gm[0]
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    for k in range(n):
        sx, sz, bx, bz = _locate(X, k, lo, inv_h, nnodes, periodic, gs, gm)
        gx = 0.0
        gz = 0.0
        v = 0.0
        if bx >= 0 and bz >= 0:
            tx = sx - np.floor(sx)
            tz = sz - np.floor(sz)
            x0, x1, x2, x3 = _w(tx)
            d0, d1, d2, d3 = _dw(tx)
            zw = _w(tz)
            zd = _dw(tz)
            r = bz * nx + bx
            for b in range(4):
                f0 = field[r]
                f1 = field[r + 1]
                f2 = field[r + 2]
                f3 = field[r + 3]
                sw = f0 * x0 + f1 * x1 + f2 * x2 + f3 * x3
                gx += zw[b] * (f0 * d0 + f1 * d1 + f2 * d2 + f3 * d3)
                gz += zd[b] * sw
                v += zw[b] * sw
                r += nx
        else:
            if not _particle_stencil(X[k], 2, lo, inv_h, 3, nnodes, periodic, gs, gm, w, dw, loc):
                return k
            for b in range(4):
                row = loc[1, b] * nx
                for a in range(4):
                    f = field[row + loc[0, a]]
                    gx += f * dw[0, a] * w[1, b]
                    gz += f * w[0, a] * dw[1, b]
                    v += f * w[0, a] * w[1, b]
        a0 = -theta[k] * gx * inv_h[0]
        a1 = -theta[k] * gz * inv_h[1] - g
        A[k, 0] = a0
        A[k, 1] = a1
        if want:
            val[k] = v
        if kick:
            V[k, vmap[0]] += h * a0
            V[k, vmap[1]] += h * a1
    return -1

@numba.njit(cache=True)
def accelerations(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A):
    """A_k = −θ_k Σ_i field_i ∇ψ_i(X_k) − g e_z (accelerations_value without the values)."""
    return accelerations_value(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm,
                               A, np.zeros(0), np.zeros((0, 1)), 0.0,
                               np.zeros(0, dtype=np.int64))



@numba.njit(cache=True, fastmath=FAST)
def interpolate(X, field, lo, inv_h, order, nnodes, periodic, gs, gm, val):
    """val[k] = Σ_i field_i ψ_i(X_k) (cubic, d = 2)."""
    n = X.shape[0]
    nx = gm[0]
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    for k in range(n):
        sx, sz, bx, bz = _locate(X, k, lo, inv_h, nnodes, periodic, gs, gm)
        v = 0.0
        if bx >= 0 and bz >= 0:
            x0, x1, x2, x3 = _w(sx - np.floor(sx))
            zw = _w(sz - np.floor(sz))
            r = bz * nx + bx
            for b in range(4):
                v += zw[b] * (field[r] * x0 + field[r + 1] * x1 + field[r + 2] * x2
                              + field[r + 3] * x3)
                r += nx
        else:
            if not _particle_stencil(X[k], 2, lo, inv_h, 3, nnodes, periodic, gs, gm, w, dw, loc):
                return k
            for b in range(4):
                row = loc[1, b] * nx
                for a in range(4):
                    v += field[row + loc[0, a]] * w[0, a] * w[1, b]
        val[k] = v
    return -1
