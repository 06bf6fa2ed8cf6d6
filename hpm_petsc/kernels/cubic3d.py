"""Fast paths for cubic B-splines in d = 3 (4×4×4 stencil), on the pattern of cubic2d.py.

Same contract as particle_mesh.py (same arguments, −1 or the first bad particle; `order` is
accepted for a uniform signature and ignored).  A particle whose stencil lies inside the
local array without wall folding takes the unrolled path; any other (near a wall, outside
the array, non-finite) goes through the generic per-particle code, which folds and
bounds-checks.  Compiled with FMA contraction only (see cubic2d.FAST).
"""
import numba
import numpy as np

from .bspline import cubic_dweights as _dw
from .bspline import cubic_weights as _w
from .cubic2d import FAST, U, _check_size, _fast_range, _first
from .particle_mesh import _particle_stencil, _wants_kick


@numba.njit(inline="always", cache=True)
def _ranges(nnodes, periodic, gs, gm):
    """The fast ranges of cubic2d._fast_range for x, y, z (6 floats)."""
    ax, bx = _fast_range(nnodes[0], periodic[0], gs[0], gm[0])
    ay, by = _fast_range(nnodes[1], periodic[1], gs[1], gm[1])
    az, bz = _fast_range(nnodes[2], periodic[2], gs[2], gm[2])
    return ax, bx, ay, by, az, bz


@numba.njit(cache=True, fastmath=FAST)
def deposit(X, q, lo, inv_h, order, nnodes, periodic, gs, gm, out):
    """out[i] += Σ_k q_k ψ_i(X_k) (cubic, d = 3)."""
    n = X.shape[0]
    nx = gm[0]
    nxy = gm[0] * gm[1]
    _check_size(out, gm)
    ax, bx, ay, by, az, bz = _ranges(nnodes, periodic, gs, gm)
    ox, oy, oz, unx, unxy = 1 + gs[0], 1 + gs[1], 1 + gs[2], U(nx), U(nxy)
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    for k in range(n):
        sx = (X[k, 0] - lo[0]) * inv_h[0]
        sy = (X[k, 1] - lo[1]) * inv_h[1]
        sz = (X[k, 2] - lo[2]) * inv_h[2]
        qk = q[k]
        if sx >= ax and sx < bx and sy >= ay and sy < by and sz >= az and sz < bz:
            x0, x1, x2, x3 = _w(sx - np.floor(sx))
            yw = _w(sy - np.floor(sy))
            zw = _w(sz - np.floor(sz))
            base = _first(sz, oz) * unxy + _first(sy, oy) * unx + _first(sx, ox)
            for c in range(4):
                qc = qk * zw[c]
                r = base + U(c) * unxy
                for b in range(4):
                    cb = qc * yw[b]
                    out[r] += cb * x0
                    out[r + U(1)] += cb * x1
                    out[r + U(2)] += cb * x2
                    out[r + U(3)] += cb * x3
                    r += unx
        else:
            if not _particle_stencil(X[k], 3, lo, inv_h, 3, nnodes, periodic, gs, gm, w, dw, loc):
                return k
            for c in range(4):
                qc = qk * w[2, c]
                oc = loc[2, c] * nxy
                for b in range(4):
                    cb = qc * w[1, b]
                    row = oc + loc[1, b] * nx
                    for a in range(4):
                        out[row + loc[0, a]] += cb * w[0, a]
    return -1


@numba.njit(cache=True, fastmath=FAST)
def accelerations_value(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A,
                        val, V, h, vmap):
    """A_k = −θ_k Σ_i field_i ∇ψ_i(X_k) − g ẑ  (cubic, d = 3), and val[k] = Σ_i field_i ψ_i(X_k)
    when val has n entries.
    With V of n rows also the closing kick V[k, vmap[a]] += h·A[k, a] in the same pass (the
    Störmer–Verlet step's last stage; no finiteness check: the next drift has it)."""
    n = X.shape[0]
    want = val.shape[0] == n
    kick = _wants_kick(V, vmap, n, X.shape[1])
    nx = gm[0]
    nxy = gm[0] * gm[1]
    _check_size(field, gm)
    ax, bx, ay, by, az, bz = _ranges(nnodes, periodic, gs, gm)
    ox, oy, oz, unx, unxy = 1 + gs[0], 1 + gs[1], 1 + gs[2], U(nx), U(nxy)
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    for k in range(n):
        sx = (X[k, 0] - lo[0]) * inv_h[0]
        sy = (X[k, 1] - lo[1]) * inv_h[1]
        sz = (X[k, 2] - lo[2]) * inv_h[2]
        gx = 0.0
        gy = 0.0
        gz = 0.0
        v = 0.0
        if sx >= ax and sx < bx and sy >= ay and sy < by and sz >= az and sz < bz:
            tx = sx - np.floor(sx)
            ty = sy - np.floor(sy)
            tz = sz - np.floor(sz)
            x0, x1, x2, x3 = _w(tx)
            d0, d1, d2, d3 = _dw(tx)
            yw = _w(ty)
            yd = _dw(ty)
            zw = _w(tz)
            zd = _dw(tz)
            base = _first(sz, oz) * unxy + _first(sy, oy) * unx + _first(sx, ox)
            for c in range(4):
                r = base + U(c) * unxy
                px = 0.0  # Σ_b ψ_b(y) Σ_a f ∂ψ_a(x)
                py = 0.0  # Σ_b ∂ψ_b(y) Σ_a f ψ_a(x)
                pz = 0.0  # Σ_b ψ_b(y) Σ_a f ψ_a(x)
                for b in range(4):
                    f0 = field[r]
                    f1 = field[r + U(1)]
                    f2 = field[r + U(2)]
                    f3 = field[r + U(3)]
                    sd = f0 * d0 + f1 * d1 + f2 * d2 + f3 * d3
                    sw = f0 * x0 + f1 * x1 + f2 * x2 + f3 * x3
                    px += yw[b] * sd
                    py += yd[b] * sw
                    pz += yw[b] * sw
                    r += unx
                gx += zw[c] * px
                gy += zw[c] * py
                gz += zd[c] * pz
                v += zw[c] * pz
        else:
            if not _particle_stencil(X[k], 3, lo, inv_h, 3, nnodes, periodic, gs, gm, w, dw, loc):
                return k
            for c in range(4):
                oc = loc[2, c] * nxy
                for b in range(4):
                    row = oc + loc[1, b] * nx
                    wbc = w[1, b] * w[2, c]
                    dbc = dw[1, b] * w[2, c]
                    bdc = w[1, b] * dw[2, c]
                    for a in range(4):
                        f = field[row + loc[0, a]]
                        gx += f * dw[0, a] * wbc
                        gy += f * w[0, a] * dbc
                        gz += f * w[0, a] * bdc
                        v += f * w[0, a] * wbc
        th = theta[k]
        A[k, 0] = -th * gx * inv_h[0]
        A[k, 1] = -th * gy * inv_h[1]
        A[k, 2] = -th * gz * inv_h[2] - g
        if want:
            val[k] = v
        if kick:
            for a in range(3):
                V[k, vmap[a]] += h * A[k, a]
    return -1

@numba.njit(cache=True)
def accelerations(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A):
    """A_k = −θ_k Σ_i field_i ∇ψ_i(X_k) − g e_z (accelerations_value without the values)."""
    return accelerations_value(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm,
                               A, np.zeros(0), np.zeros((0, 1)), 0.0,
                               np.zeros(0, dtype=np.int64))



@numba.njit(cache=True, fastmath=FAST)
def interpolate(X, field, lo, inv_h, order, nnodes, periodic, gs, gm, val):
    """val[k] = Σ_i field_i ψ_i(X_k) (cubic, d = 3)."""
    n = X.shape[0]
    nx = gm[0]
    nxy = gm[0] * gm[1]
    _check_size(field, gm)
    ax, bx, ay, by, az, bz = _ranges(nnodes, periodic, gs, gm)
    ox, oy, oz, unx, unxy = 1 + gs[0], 1 + gs[1], 1 + gs[2], U(nx), U(nxy)
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    for k in range(n):
        sx = (X[k, 0] - lo[0]) * inv_h[0]
        sy = (X[k, 1] - lo[1]) * inv_h[1]
        sz = (X[k, 2] - lo[2]) * inv_h[2]
        v = 0.0
        if sx >= ax and sx < bx and sy >= ay and sy < by and sz >= az and sz < bz:
            x0, x1, x2, x3 = _w(sx - np.floor(sx))
            yw = _w(sy - np.floor(sy))
            zw = _w(sz - np.floor(sz))
            base = _first(sz, oz) * unxy + _first(sy, oy) * unx + _first(sx, ox)
            for c in range(4):
                r = base + U(c) * unxy
                p = 0.0
                for b in range(4):
                    p += yw[b] * (field[r] * x0 + field[r + U(1)] * x1 + field[r + U(2)] * x2
                                  + field[r + U(3)] * x3)
                    r += unx
                v += zw[c] * p
        else:
            if not _particle_stencil(X[k], 3, lo, inv_h, 3, nnodes, periodic, gs, gm, w, dw, loc):
                return k
            for c in range(4):
                oc = loc[2, c] * nxy
                for b in range(4):
                    row = oc + loc[1, b] * nx
                    wbc = w[1, b] * w[2, c]
                    for a in range(4):
                        v += field[row + loc[0, a]] * w[0, a] * wbc
        val[k] = v
    return -1
