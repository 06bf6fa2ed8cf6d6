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
from .cubic2d import (_NO_FLAT, FAST, U, CellRuns, _check_size, _fast_range, _first,
                      _run_bounds, _run_starts, _runs_for)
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


# ----------------------------------------------------------------------------------------
# cell runs (as in cubic2d): particles sorted by cell share their cell's 64 field values
# ----------------------------------------------------------------------------------------
@numba.njit(cache=True, fastmath=FAST)
def cell_runs3(X, lo, inv_h, order, nnodes, periodic, gs, gm, key, starts):
    """cubic2d.cell_runs for d = 3: key[k] = the local index of the first of particle k's 64
    stencil nodes when the stencil lies in the fast ranges, −1 or −2 (alternating) otherwise;
    starts of the m runs, starts[m] = n.  Returns m."""
    n = X.shape[0]
    if X.shape[1] != 3 or key.shape[0] < n or starts.shape[0] < n + 1 or \
            gm[0] * gm[1] * gm[2] >= 2 ** 31:
        raise ValueError("cell_runs3: X must be (n, 3), key of n entries, starts of n + 1, "
                         "the local grid below 2**31 nodes")
    ax, bx, ay, by, az, bz = _ranges(nnodes, periodic, gs, gm)
    ox, oy, oz, nx, nxy = 1 + gs[0], 1 + gs[1], 1 + gs[2], gm[0], gm[0] * gm[1]
    lo0, lo1, lo2, ih0, ih1, ih2 = lo[0], lo[1], lo[2], inv_h[0], inv_h[1], inv_h[2]
    Xf = X.reshape(-1)
    for j in range(n):
        k = U(j)
        sx = (Xf[U(3) * k] - lo0) * ih0
        sy = (Xf[U(3) * k + U(1)] - lo1) * ih1
        sz = (Xf[U(3) * k + U(2)] - lo2) * ih2
        fast = (sx >= ax) & (sx < bx) & (sy >= ay) & (sy < by) & (sz >= az) & (sz < bz)
        c = (int(np.floor(sz)) - oz) * nxy + (int(np.floor(sy)) - oy) * nx + \
            (int(np.floor(sx)) - ox)
        key[k] = np.int32(c if fast else -1 - (j & 1))
    return _run_starts(key, starts, n)


@numba.njit(inline="always", cache=True, fastmath=FAST)
def _run_gather3(Xf, theta, field, r, unx, unxy, k0, k1, lo0, lo1, lo2, ih0, ih1, ih2, g, Af,
                 val, want):
    """accelerations_value's fast path for the particles k0 … k1 − 1 of one cell whose 4×4×4
    stencil starts at local index r: its 64 field values are loaded once into scalars (no
    array the loop could alias), and the loop over the particles has no indirect access,
    so LLVM vectorises it.  Written out by a script: f{c}{b}{a} is the node (x + a, y + b,
    z + c) of the stencil."""
    o00 = r + U(0) * unxy + U(0) * unx
    f000, f001, f002, f003 = field[o00], field[o00 + U(1)], field[o00 + U(2)], field[o00 + U(3)]
    o01 = r + U(0) * unxy + U(1) * unx
    f010, f011, f012, f013 = field[o01], field[o01 + U(1)], field[o01 + U(2)], field[o01 + U(3)]
    o02 = r + U(0) * unxy + U(2) * unx
    f020, f021, f022, f023 = field[o02], field[o02 + U(1)], field[o02 + U(2)], field[o02 + U(3)]
    o03 = r + U(0) * unxy + U(3) * unx
    f030, f031, f032, f033 = field[o03], field[o03 + U(1)], field[o03 + U(2)], field[o03 + U(3)]
    o10 = r + U(1) * unxy + U(0) * unx
    f100, f101, f102, f103 = field[o10], field[o10 + U(1)], field[o10 + U(2)], field[o10 + U(3)]
    o11 = r + U(1) * unxy + U(1) * unx
    f110, f111, f112, f113 = field[o11], field[o11 + U(1)], field[o11 + U(2)], field[o11 + U(3)]
    o12 = r + U(1) * unxy + U(2) * unx
    f120, f121, f122, f123 = field[o12], field[o12 + U(1)], field[o12 + U(2)], field[o12 + U(3)]
    o13 = r + U(1) * unxy + U(3) * unx
    f130, f131, f132, f133 = field[o13], field[o13 + U(1)], field[o13 + U(2)], field[o13 + U(3)]
    o20 = r + U(2) * unxy + U(0) * unx
    f200, f201, f202, f203 = field[o20], field[o20 + U(1)], field[o20 + U(2)], field[o20 + U(3)]
    o21 = r + U(2) * unxy + U(1) * unx
    f210, f211, f212, f213 = field[o21], field[o21 + U(1)], field[o21 + U(2)], field[o21 + U(3)]
    o22 = r + U(2) * unxy + U(2) * unx
    f220, f221, f222, f223 = field[o22], field[o22 + U(1)], field[o22 + U(2)], field[o22 + U(3)]
    o23 = r + U(2) * unxy + U(3) * unx
    f230, f231, f232, f233 = field[o23], field[o23 + U(1)], field[o23 + U(2)], field[o23 + U(3)]
    o30 = r + U(3) * unxy + U(0) * unx
    f300, f301, f302, f303 = field[o30], field[o30 + U(1)], field[o30 + U(2)], field[o30 + U(3)]
    o31 = r + U(3) * unxy + U(1) * unx
    f310, f311, f312, f313 = field[o31], field[o31 + U(1)], field[o31 + U(2)], field[o31 + U(3)]
    o32 = r + U(3) * unxy + U(2) * unx
    f320, f321, f322, f323 = field[o32], field[o32 + U(1)], field[o32 + U(2)], field[o32 + U(3)]
    o33 = r + U(3) * unxy + U(3) * unx
    f330, f331, f332, f333 = field[o33], field[o33 + U(1)], field[o33 + U(2)], field[o33 + U(3)]
    for j in range(k0, k1):
        k = U(j)
        sx = (Xf[U(3) * k] - lo0) * ih0
        sy = (Xf[U(3) * k + U(1)] - lo1) * ih1
        sz = (Xf[U(3) * k + U(2)] - lo2) * ih2
        tx = sx - np.floor(sx)
        ty = sy - np.floor(sy)
        tz = sz - np.floor(sz)
        x0, x1, x2, x3 = _w(tx)
        d0, d1, d2, d3 = _dw(tx)
        y0, y1, y2, y3 = _w(ty)
        e0, e1, e2, e3 = _dw(ty)
        z0, z1, z2, z3 = _w(tz)
        c0, c1, c2, c3 = _dw(tz)
        sd00 = f000 * d0 + f001 * d1 + f002 * d2 + f003 * d3
        sw00 = f000 * x0 + f001 * x1 + f002 * x2 + f003 * x3
        sd01 = f010 * d0 + f011 * d1 + f012 * d2 + f013 * d3
        sw01 = f010 * x0 + f011 * x1 + f012 * x2 + f013 * x3
        sd02 = f020 * d0 + f021 * d1 + f022 * d2 + f023 * d3
        sw02 = f020 * x0 + f021 * x1 + f022 * x2 + f023 * x3
        sd03 = f030 * d0 + f031 * d1 + f032 * d2 + f033 * d3
        sw03 = f030 * x0 + f031 * x1 + f032 * x2 + f033 * x3
        px0 = y0 * sd00 + y1 * sd01 + y2 * sd02 + y3 * sd03
        py0 = e0 * sw00 + e1 * sw01 + e2 * sw02 + e3 * sw03
        pz0 = y0 * sw00 + y1 * sw01 + y2 * sw02 + y3 * sw03
        sd10 = f100 * d0 + f101 * d1 + f102 * d2 + f103 * d3
        sw10 = f100 * x0 + f101 * x1 + f102 * x2 + f103 * x3
        sd11 = f110 * d0 + f111 * d1 + f112 * d2 + f113 * d3
        sw11 = f110 * x0 + f111 * x1 + f112 * x2 + f113 * x3
        sd12 = f120 * d0 + f121 * d1 + f122 * d2 + f123 * d3
        sw12 = f120 * x0 + f121 * x1 + f122 * x2 + f123 * x3
        sd13 = f130 * d0 + f131 * d1 + f132 * d2 + f133 * d3
        sw13 = f130 * x0 + f131 * x1 + f132 * x2 + f133 * x3
        px1 = y0 * sd10 + y1 * sd11 + y2 * sd12 + y3 * sd13
        py1 = e0 * sw10 + e1 * sw11 + e2 * sw12 + e3 * sw13
        pz1 = y0 * sw10 + y1 * sw11 + y2 * sw12 + y3 * sw13
        sd20 = f200 * d0 + f201 * d1 + f202 * d2 + f203 * d3
        sw20 = f200 * x0 + f201 * x1 + f202 * x2 + f203 * x3
        sd21 = f210 * d0 + f211 * d1 + f212 * d2 + f213 * d3
        sw21 = f210 * x0 + f211 * x1 + f212 * x2 + f213 * x3
        sd22 = f220 * d0 + f221 * d1 + f222 * d2 + f223 * d3
        sw22 = f220 * x0 + f221 * x1 + f222 * x2 + f223 * x3
        sd23 = f230 * d0 + f231 * d1 + f232 * d2 + f233 * d3
        sw23 = f230 * x0 + f231 * x1 + f232 * x2 + f233 * x3
        px2 = y0 * sd20 + y1 * sd21 + y2 * sd22 + y3 * sd23
        py2 = e0 * sw20 + e1 * sw21 + e2 * sw22 + e3 * sw23
        pz2 = y0 * sw20 + y1 * sw21 + y2 * sw22 + y3 * sw23
        sd30 = f300 * d0 + f301 * d1 + f302 * d2 + f303 * d3
        sw30 = f300 * x0 + f301 * x1 + f302 * x2 + f303 * x3
        sd31 = f310 * d0 + f311 * d1 + f312 * d2 + f313 * d3
        sw31 = f310 * x0 + f311 * x1 + f312 * x2 + f313 * x3
        sd32 = f320 * d0 + f321 * d1 + f322 * d2 + f323 * d3
        sw32 = f320 * x0 + f321 * x1 + f322 * x2 + f323 * x3
        sd33 = f330 * d0 + f331 * d1 + f332 * d2 + f333 * d3
        sw33 = f330 * x0 + f331 * x1 + f332 * x2 + f333 * x3
        px3 = y0 * sd30 + y1 * sd31 + y2 * sd32 + y3 * sd33
        py3 = e0 * sw30 + e1 * sw31 + e2 * sw32 + e3 * sw33
        pz3 = y0 * sw30 + y1 * sw31 + y2 * sw32 + y3 * sw33
        th = theta[k]
        Af[U(3) * k] = -th * (z0 * px0 + z1 * px1 + z2 * px2 + z3 * px3) * ih0
        Af[U(3) * k + U(1)] = -th * (z0 * py0 + z1 * py1 + z2 * py2 + z3 * py3) * ih1
        Af[U(3) * k + U(2)] = -th * (c0 * pz0 + c1 * pz1 + c2 * pz2 + c3 * pz3) * ih2 - g
        if want:
            val[k] = z0 * pz0 + z1 * pz1 + z2 * pz2 + z3 * pz3


@numba.njit(cache=True, fastmath=FAST)
def gather_cells3(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A, val, V,
                  h, vmap, Vf, key, starts, m):
    """accelerations_value (same contract, the same arithmetic per particle) over the runs of
    cell_runs3: a run's 64 field values are loaded once and the loop over its particles is
    vectorised (_run_gather3); particles of no fast run take accelerations_value's checked
    path one by one.  X, A: C-contiguous (n, 3); Vf: V seen flat when V is (n, 3) with vmap
    (0, 1, 2) (its kick is then one loop per run), else empty (`gather` checks)."""
    n = X.shape[0]
    if X.shape[1] != 3 or A.shape[0] != n or A.shape[1] != 3 or theta.shape[0] < n or \
            key.shape[0] < n:
        raise ValueError("gather_cells3: X, A must be (n, 3), theta and key of n")
    want = val.shape[0] == n
    kick = _wants_kick(V, vmap, n, 3)
    flat_kick = kick and Vf.shape[0] == 3 * n and V.shape[1] == 3 and vmap[0] == 0 and \
        vmap[1] == 1 and vmap[2] == 2
    _check_size(field, gm)
    nx, nxy = gm[0], gm[0] * gm[1]
    rmax = (gm[2] - 4) * nxy + (gm[1] - 4) * nx + gm[0] - 4
    lo0, lo1, lo2, ih0, ih1, ih2 = lo[0], lo[1], lo[2], inv_h[0], inv_h[1], inv_h[2]
    Xf = X.reshape(-1)
    Af = A.reshape(-1)
    for i in range(m):
        k, e, r = _run_bounds(key, starts, i, n, rmax)
        if r >= 0:
            _run_gather3(Xf, theta, field, U(r), U(nx), U(nxy), k, e, lo0, lo1, lo2, ih0, ih1,
                         ih2, g, Af, val, want)
        else:
            for j in range(k, e):
                if accelerations_value(X[j:j + 1], field, theta[j:j + 1], g, lo, inv_h, order,
                                       nnodes, periodic, gs, gm, A[j:j + 1],
                                       val[j:j + 1] if want else val[:0], V[:0], 0.0,
                                       vmap) >= 0:
                    return j
        if flat_kick:
            for j in range(U(3) * U(k), U(3) * U(e)):
                Vf[j] += h * Af[j]
        elif kick:
            for j in range(k, e):
                for a in range(3):
                    V[j, vmap[a]] += h * A[j, a]
    return -1


class CellRuns3(CellRuns):
    """CellRuns for d = 3 (cell_runs3)."""

    def __init__(self):
        super().__init__(cell_runs3)


_RUNS3 = CellRuns3()


def gather(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A, val, V, h, vmap,
           runs=None):
    """accelerations_value's entry in the 3D kernel set: gather_cells3 on C-contiguous (n, 3)
    X and A (the swarm's fields), over `runs` if they describe X, else over runs found here;
    accelerations_value otherwise."""
    n = X.shape[0]
    if not (X.flags.c_contiguous and A.flags.c_contiguous and X.ndim == 2 and X.shape[1] == 3):
        return accelerations_value(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs,
                                   gm, A, val, V, h, vmap)
    runs = _runs_for(X, runs, (lo, inv_h, order, nnodes, periodic, gs, gm), True, _RUNS3)
    flat = V.shape == (n, 3) and V.flags.c_contiguous and vmap.shape[0] == 3
    return gather_cells3(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A,
                         val if val.shape[0] == n else _NO_FLAT, V, h, vmap,
                         V.reshape(-1) if flat else _NO_FLAT, runs.key, runs.starts, runs.m)
