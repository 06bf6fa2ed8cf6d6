"""Particle → grid deposit (3.8) and grid → particle gradient gather (3.9), for d = 1, 2, 3.

Conventions shared by all kernels
---------------------------------
X        (n, d) particle positions
lo, inv_h (d,)  domain lower corner and 1/Δ per direction
nnodes   (d,)   global node count per direction (walls: cells + 1, periodic: cells)
periodic (d,)   1 where the direction is periodic
gs, gm   (3,)   ghost-region start (global node index, may be negative when periodic) and
                size of the ghosted local array per direction, x fastest; unused directions
                have gs = 0, gm = 1
Near a wall the spline is folded (even reflection about the wall node), which keeps the
partition of unity on [lo, hi] and gives γ = Δ/2 at wall nodes.

Each kernel returns −1, or the index of the first particle whose stencil would leave the
local array (a particle outside the grid or outside this rank's subdomain); in that case
nothing is written for that particle and the caller raises an error.
"""
import numba
import numpy as np

from .bspline import second_derivative_weights, stencil


@numba.njit(inline="always", cache=True)
def _node_index(first, q, nn, per, gs, gm):
    g = first + q
    if per == 0:
        if g < 0:
            g = -g
        elif g > nn - 1:
            g = 2 * (nn - 1) - g
    loc = g - gs
    if loc < 0 or loc >= gm:
        return -1
    return loc


@numba.njit(cache=True)
def _particle_stencil(x, d, lo, inv_h, order, nnodes, periodic, gs, gm, w, dw, loc):
    """Weights and local node indices of one particle; False if it does not fit the array."""
    for a in range(3):
        if a >= d:
            w[a, 0] = 1.0
            dw[a, 0] = 0.0
            loc[a, 0] = 0
            continue
        s = (x[a] - lo[a]) * inv_h[a]
        if not np.isfinite(s):
            return False
        if periodic[a] != 0 and s >= nnodes[a] and s < nnodes[a] + 1.0:
            s -= nnodes[a]  # x just below hi whose (x − lo)/Δ rounded up to the period
        if periodic[a] == 0:
            top = nnodes[a] - 1
            if s > top and s <= top * (1.0 + 1e-12):
                s = float(top)  # on the upper wall up to rounding of (x − lo)/Δ
            if s < 0.0 or s > top:
                return False  # outside the walls: folding would hide it
        first = stencil(s, order, w[a], dw[a])
        for q in range(order + 1):
            li = _node_index(first, q, nnodes[a], periodic[a], gs[a], gm[a])
            if li < 0:
                return False
            loc[a, q] = li
    return True


@numba.njit(inline="always", cache=True)
def _wants_kick(V, vmap, n, d):
    """accelerations_value's kick flag: V has the n particles' rows (vmap checked against V's
    components, so the kick cannot index outside V)."""
    if V.shape[0] != n or vmap.shape[0] != d:
        return False
    for a in range(d):
        if vmap[a] < 0 or vmap[a] >= V.shape[1]:
            raise ValueError("vmap entry out of range of V's components")
    return True


@numba.njit(cache=True)
def deposit(X, q, lo, inv_h, order, nnodes, periodic, gs, gm, out):
    """out[i] += Σ_k q_k ψ_i(X_k) on the ghosted local array `out` (flat, x fastest)."""
    n, d = X.shape
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    s0 = order + 1
    s1 = order + 1 if d > 1 else 1
    s2 = order + 1 if d > 2 else 1
    nx = gm[0]
    nxy = gm[0] * gm[1]
    for k in range(n):
        if not _particle_stencil(X[k], d, lo, inv_h, order, nnodes, periodic, gs, gm, w, dw, loc):
            return k
        qk = q[k]
        for c in range(s2):
            wc = qk * w[2, c]
            oc = loc[2, c] * nxy
            for b in range(s1):
                wb = wc * w[1, b]
                ob = oc + loc[1, b] * nx
                for a in range(s0):
                    out[ob + loc[0, a]] += wb * w[0, a]
    return -1


@numba.njit(cache=True)
def gather_gradient(X, field, lo, inv_h, order, nnodes, periodic, gs, gm, grad):
    """grad[k, :] = Σ_i field_i ∇ψ_i(X_k) from the ghosted local array `field`."""
    n, d = X.shape
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    s0 = order + 1
    s1 = order + 1 if d > 1 else 1
    s2 = order + 1 if d > 2 else 1
    nx = gm[0]
    nxy = gm[0] * gm[1]
    for k in range(n):
        if not _particle_stencil(X[k], d, lo, inv_h, order, nnodes, periodic, gs, gm, w, dw, loc):
            return k
        g0 = 0.0
        g1 = 0.0
        g2 = 0.0
        for c in range(s2):
            oc = loc[2, c] * nxy
            for b in range(s1):
                ob = oc + loc[1, b] * nx
                wbc = w[1, b] * w[2, c]
                dbc = dw[1, b] * w[2, c]
                bdc = w[1, b] * dw[2, c]
                for a in range(s0):
                    f = field[ob + loc[0, a]]
                    g0 += f * dw[0, a] * wbc
                    g1 += f * w[0, a] * dbc
                    g2 += f * w[0, a] * bdc
        grad[k, 0] = g0 * inv_h[0]
        if d > 1:
            grad[k, 1] = g1 * inv_h[1]
        if d > 2:
            grad[k, 2] = g2 * inv_h[2]
    return -1


@numba.njit(cache=True)
def interpolate(X, field, lo, inv_h, order, nnodes, periodic, gs, gm, val):
    """val[k] = Σ_i field_i ψ_i(X_k)  (the interpolation formula of §3.2.2)."""
    n, d = X.shape
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    s0 = order + 1
    s1 = order + 1 if d > 1 else 1
    s2 = order + 1 if d > 2 else 1
    nx = gm[0]
    nxy = gm[0] * gm[1]
    for k in range(n):
        if not _particle_stencil(X[k], d, lo, inv_h, order, nnodes, periodic, gs, gm, w, dw, loc):
            return k
        v = 0.0
        for c in range(s2):
            oc = loc[2, c] * nxy
            for b in range(s1):
                ob = oc + loc[1, b] * nx
                wbc = w[1, b] * w[2, c]
                for a in range(s0):
                    v += field[ob + loc[0, a]] * w[0, a] * wbc
        val[k] = v
    return -1


@numba.njit(cache=True)
def accelerations_value(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A,
                        val, V, h, vmap):
    """A[k, :] = −θ_k Σ_i field_i ∇ψ_i(X_k), and −g more in the last (vertical) component:
    the gather (3.9) fused with the θ factor, for any d and order; and val[k] = Σ_i field_i
    ψ_i(X_k) when val has n entries.
    With V of n rows also the closing kick V[k, vmap[a]] += h·A[k, a] in the same pass (the
    Störmer–Verlet step's last stage; no finiteness check: the next drift has it)."""
    n, d = X.shape
    want = val.shape[0] == n
    kick = _wants_kick(V, vmap, n, X.shape[1])
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    s0 = order + 1
    s1 = order + 1 if d > 1 else 1
    s2 = order + 1 if d > 2 else 1
    nx = gm[0]
    nxy = gm[0] * gm[1]
    for k in range(n):
        if not _particle_stencil(X[k], d, lo, inv_h, order, nnodes, periodic, gs, gm, w, dw, loc):
            return k
        g0 = 0.0
        g1 = 0.0
        g2 = 0.0
        v = 0.0
        for c in range(s2):
            oc = loc[2, c] * nxy
            for b in range(s1):
                ob = oc + loc[1, b] * nx
                wbc = w[1, b] * w[2, c]
                dbc = dw[1, b] * w[2, c]
                bdc = w[1, b] * dw[2, c]
                for a in range(s0):
                    f = field[ob + loc[0, a]]
                    g0 += f * dw[0, a] * wbc
                    g1 += f * w[0, a] * dbc
                    g2 += f * w[0, a] * bdc
                    v += f * w[0, a] * wbc
        if want:
            val[k] = v
        th = theta[k]
        A[k, 0] = -th * g0 * inv_h[0]
        if d > 1:
            A[k, 1] = -th * g1 * inv_h[1]
        if d > 2:
            A[k, 2] = -th * g2 * inv_h[2]
        A[k, d - 1] -= g
        if kick:
            for a in range(d):
                V[k, vmap[a]] += h * A[k, a]
    return -1


@numba.njit(cache=True)
def accelerations(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A):
    """A_k = −θ_k Σ_i field_i ∇ψ_i(X_k) − g e_z (accelerations_value without the values)."""
    return accelerations_value(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm,
                               A, np.zeros(0), np.zeros((0, 1)), 0.0,
                               np.zeros(0, dtype=np.int64))


@numba.njit(cache=True)
def second_z(X, field, lo, inv_h, order, nnodes, periodic, gs, gm, val):
    """val[k] = Σ_i field_i ∂²ψ_i(X_k)/∂Z², Z the last direction (ω² = θ Σ π_i ∂²_Z ψ_i, §3.2.3).

    Same folding at walls as the other kernels (the folded spline is even about the wall
    node).  Order 1 gives 0: its second derivative is concentrated on the nodes."""
    n, d = X.shape
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    s0 = order + 1
    s1 = order + 1 if d > 1 else 1
    s2 = order + 1 if d > 2 else 1
    nx = gm[0]
    nxy = gm[0] * gm[1]
    z = d - 1
    scale = inv_h[z] * inv_h[z]
    for k in range(n):
        if not _particle_stencil(X[k], d, lo, inv_h, order, nnodes, periodic, gs, gm, w, dw, loc):
            return k
        # the Z coordinate exactly as _particle_stencil computed it (same first node)
        s = (X[k, z] - lo[z]) * inv_h[z]
        if periodic[z] == 0:
            top = nnodes[z] - 1
            if s > top and s <= top * (1.0 + 1e-12):
                s = float(top)
        second_derivative_weights(s, order, w[z])
        v = 0.0
        for c in range(s2):
            oc = loc[2, c] * nxy
            for b in range(s1):
                ob = oc + loc[1, b] * nx
                wbc = w[1, b] * w[2, c]
                for a in range(s0):
                    v += field[ob + loc[0, a]] * w[0, a] * wbc
        val[k] = v * scale
    return -1


@numba.njit(cache=True)
def owner_cells(X, lo, inv_h, cells, periodic, cell):
    """cell[k, a] = index of the grid cell holding X_k in direction a (wrapped when periodic).

    Returns −1, or the index of the first particle outside the domain (or non-finite)."""
    n, d = X.shape
    for k in range(n):
        for a in range(d):
            s = (X[k, a] - lo[a]) * inv_h[a]
            if not np.isfinite(s):
                return k
            j = int(np.floor(s))
            if periodic[a]:
                j = j % cells[a]
            else:
                if s < 0.0 or s > cells[a] * (1.0 + 1e-12):
                    return k
                if j >= cells[a]:
                    j = cells[a] - 1
            cell[k, a] = j
    return -1


@numba.njit(cache=True)
def displace(X, X0, D, h, lo, hi, periodic, reflect_D):
    """X = X0 + h D, wrapped in periodic directions and folded at walls (x → 2·wall − x);
    with reflect_D the folded component of D is reversed too (elastic reflection).  X may be X0.

    Returns −1, or the first particle that would move a domain length or more (a blow-up)."""
    n, d = X.shape
    for k in range(n):
        for a in range(d):
            step = h * D[k, a]
            L = hi[a] - lo[a]
            if not (abs(step) < L):  # also NaN / inf
                return k
            x = X0[k, a] + step
            if periodic[a]:
                if x < lo[a]:
                    x += L
                elif x >= hi[a]:
                    x -= L
                if x >= hi[a]:  # x = hi − tiny rounded up
                    x = lo[a]
            else:
                if x < lo[a] or x > hi[a]:
                    x = 2.0 * (lo[a] if x < lo[a] else hi[a]) - x
                    if reflect_D:
                        D[k, a] = -D[k, a]
                if x < lo[a] or x > hi[a]:
                    return k
            X[k, a] = x
    return -1


@numba.njit(cache=True)
def drift(X, V, dt, lo, hi, periodic):
    """X += dt V with elastic reflection at walls (v → −v) and wrapping when periodic."""
    return displace(X, X, V, dt, lo, hi, periodic, True)


@numba.njit(inline="always", cache=True)
def _inside2(Xf, k, l0, l1, i0, i1, a0, b0, a1, b1):
    s0 = (Xf[np.uint64(2) * k] - l0) * i0
    s1 = (Xf[np.uint64(2) * k + np.uint64(1)] - l1) * i1
    return (s0 >= a0) & (s0 < b0) & (s1 >= a1) & (s1 < b1)


@numba.njit(inline="always", cache=True)
def _inside3(Xf, k, l0, l1, l2, i0, i1, i2, a0, b0, a1, b1, a2, b2):
    s0 = (Xf[np.uint64(3) * k] - l0) * i0
    s1 = (Xf[np.uint64(3) * k + np.uint64(1)] - l1) * i1
    s2 = (Xf[np.uint64(3) * k + np.uint64(2)] - l2) * i2
    return (s0 >= a0) & (s0 < b0) & (s1 >= a1) & (s1 < b1) & (s2 >= a2) & (s2 < b2)


@numba.njit(cache=True)
def _maybe_outside(X, lo, inv_h, first, last, idx):
    """idx[:c] = the particles not inside [first, last) by the fast test of outside_indices
    (no wrap, no clamp; NaN fails it), c returned.  For d = 2 and 3 a vectorised count comes
    first (X seen flat, constant stride), and the list only when the count is not 0: in most
    steps no particle is near leaving."""
    n, d = X.shape
    U = np.uint64
    Xf = X.reshape(-1)
    c = 0
    if d == 2:
        l0, l1, i0, i1 = lo[0], lo[1], inv_h[0], inv_h[1]
        a0, b0, a1, b1 = first[0], last[0], first[1], last[1]
        for j in range(n):
            c += 0 if _inside2(Xf, U(j), l0, l1, i0, i1, a0, b0, a1, b1) else 1
        if c == 0:
            return 0
        c = 0
        for j in range(n):
            idx[c] = j
            c += 0 if _inside2(Xf, U(j), l0, l1, i0, i1, a0, b0, a1, b1) else 1
    elif d == 3:
        l0, l1, l2, i0, i1, i2 = lo[0], lo[1], lo[2], inv_h[0], inv_h[1], inv_h[2]
        a0, b0, a1, b1, a2, b2 = first[0], last[0], first[1], last[1], first[2], last[2]
        for j in range(n):
            c += 0 if _inside3(Xf, U(j), l0, l1, l2, i0, i1, i2, a0, b0, a1, b1, a2, b2) else 1
        if c == 0:
            return 0
        c = 0
        for j in range(n):
            idx[c] = j
            c += 0 if _inside3(Xf, U(j), l0, l1, l2, i0, i1, i2, a0, b0, a1, b1, a2, b2) else 1
    else:
        for j in range(n):
            s0 = (X[j, 0] - lo[0]) * inv_h[0]
            idx[c] = j
            c += 0 if (s0 >= first[0]) & (s0 < last[0]) else 1
    return c


@numba.njit(cache=True)
def outside_indices(X, lo, inv_h, cells, periodic, first, last, idx):
    """The particles whose cell (computed exactly as in owner_cells) is not in this rank's cell
    range [first, last) in every direction: their number, and their indices in idx[:count]
    (idx must have X.shape[0] entries; X C-contiguous).

    A coordinate with first ≤ s < last is inside without more work (floor(s) is then in the
    range and needs neither wrap nor clamp): one branch-free pass lists the particles that
    fail that test (_maybe_outside), and only they take owner_cells' exact path."""
    n, d = X.shape
    if idx.shape[0] < n or d < 1 or d > 3:
        raise ValueError("outside_indices: idx needs an entry per particle, X 1 to 3 columns")
    m = _maybe_outside(X, lo, inv_h, first, last, idx)
    c = 0
    for i in range(m):
        k = idx[i]
        out = False
        for a in range(d):
            s = (X[k, a] - lo[a]) * inv_h[a]
            if s >= first[a] and s < last[a]:
                continue
            if not np.isfinite(s):
                out = True
                break
            j = int(np.floor(s))
            if periodic[a]:
                j = j % cells[a]
            elif j >= cells[a]:
                j = cells[a] - 1
            if j < first[a] or j >= last[a]:
                out = True
                break
        if out:
            idx[c] = k  # c ≤ i: the list is compacted in place
            c += 1
    return c


@numba.njit(cache=True)
def cell_order(X, lo, inv_h, cells, order):
    """order = the stable permutation that sorts the particles by cell (row-major, the last
    direction slowest; a coordinate outside the grid or non-finite counts as the nearest end
    cell): a counting sort, O(n + cells).  Returns True unless order is the identity."""
    n, d = X.shape
    ncell = 1
    for a in range(d):
        ncell *= cells[a]
    key = np.empty(n, dtype=np.int64)
    count = np.zeros(ncell + 1, dtype=np.int64)
    for k in range(n):
        c = 0
        for a in range(d - 1, -1, -1):
            s = (X[k, a] - lo[a]) * inv_h[a]
            j = 0
            if s >= cells[a] - 1.0:
                j = cells[a] - 1
            elif s >= 1.0:
                j = int(s)
            c = c * cells[a] + j
        key[k] = c
        count[c + 1] += 1
    for c in range(ncell):
        count[c + 1] += count[c]
    moved = False
    for k in range(n):
        c = key[k]
        order[count[c]] = k
        if count[c] != k:
            moved = True
        count[c] += 1
    return moved


@numba.njit(cache=True)
def count_outside(X, lo, inv_h, cells, periodic, first, last):
    """Number of particles whose cell (computed exactly as in owner_cells) is not in this
    rank's cell range [first, last) in every direction (outside_indices without the list)."""
    return outside_indices(X, lo, inv_h, cells, periodic, first, last,
                           np.empty(X.shape[0], dtype=np.int64))


@numba.njit(cache=True)
def kick_drift(X, V, A, h, dt, lo, hi, periodic):
    """V += h A, then drift (see `drift`); one pass over the particles."""
    n, d = V.shape
    for k in range(n):
        for a in range(d):
            V[k, a] += h * A[k, a]
    return drift(X, V, dt, lo, hi, periodic)


@numba.njit(cache=True)
def kick(V, A, h):
    """V += h A."""
    n, d = V.shape
    for k in range(n):
        for a in range(d):
            V[k, a] += h * A[k, a]
