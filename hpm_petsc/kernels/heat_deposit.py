"""The heating substep fused into the deposit (3.7)+(3.8): one pass, one set of weights.

For the midpoint heating splitting (stepping/base.py) the θ update of step n → n + 1 is the
heating at the midpoint of the drift, evaluated at the end positions X = X^{n+1} by a Taylor
step back along the drift velocity V = v^{n+1/2}:

    θ_k += h [f − (h/2) V·∇f](X_k),   f = Q(·, t^{n+1/2}) / P,
    ∇f = (∇Q − f ∇P) / P,             P = Σ_i P_i ψ_i  (P = 1.5 π*^n − 0.5 π*^{n−1})

followed at once by the deposit q_k = scale · m_k θ_k, out_i += q_k ψ_i(X_k), with the same
spline weights.  Q = amp·[G_h − G_c], G = exp(−|X − x_c|²/(2σ²)) with periodic distances; the
exponentials come in precomputed (`heat_exponents` + numpy's vectorised exp: the compiled
loop would call libm's scalar exp).  ∇G = −(X − x_c) G/σ².

Same contract as particle_mesh.py: −1, or the first particle that does not fit the local
array or sees P ≤ 0 (nothing is written for it; `status` tells which: 1 off the array,
2 P ≤ 0).
"""
import numba
import numpy as np

from .bspline import cubic_dweights as _dw
from .bspline import cubic_weights as _w
from .cubic2d import _fast_base as _base
from .particle_mesh import _particle_stencil

FAST = {"contract", "nsz"}  # FMA contraction; NaN/inf semantics kept


@numba.njit(cache=True)
def heat_exponents(X, heat, cool, inv2s2, length, periodic, out):
    """out[k] = −|X_k − heat|²/(2σ²), out[n + k] = −|X_k − cool|²/(2σ²) (periodic distances)."""
    n, d = X.shape
    inv_len = 1.0 / length
    for k in range(n):
        rh = 0.0
        rc = 0.0
        for a in range(d):
            dh = X[k, a] - heat[a]
            dc = X[k, a] - cool[a]
            if periodic[a]:
                dh -= length[a] * np.floor(dh * inv_len[a] + 0.5)
                dc -= length[a] * np.floor(dc * inv_len[a] + 0.5)
            rh += dh * dh
            rc += dc * dc
        out[k] = -rh * inv2s2
        out[n + k] = -rc * inv2s2


@numba.njit(inline="always", cache=True)
def _increment(X, V, vmap, G, k, n, heat, cool, c2, length, inv_len, periodic, amp, h, p,
               g0, g1, g2):
    """h·amp·[f − (h/2) V·∇f] for particle k, given P = p and ∇P = (g0, g1, g2)."""
    gh = G[k]
    gc = G[n + k]
    ip = 1.0 / p
    f = (gh - gc) * ip
    d = X.shape[1]
    vdot = 0.0
    for a in range(d):
        dh = X[k, a] - heat[a]
        dc = X[k, a] - cool[a]
        if periodic[a]:
            dh -= length[a] * np.floor(dh * inv_len[a] + 0.5)
            dc -= length[a] * np.floor(dc * inv_len[a] + 0.5)
        gp = g0 if a == 0 else (g1 if a == 1 else g2)
        vdot += V[k, vmap[a]] * (-c2 * (dh * gh - dc * gc) - f * gp)
    return amp * h * (f - 0.5 * h * vdot * ip)


@numba.njit(cache=True, fastmath=FAST)
def heat_deposit(X, V, vmap, m, theta, scale, G, amp, h, heat, cool, c2, length, hperiodic,
                 P, lo, inv_h, order, nnodes, periodic, gs, gm, out, status):
    """Midpoint heating of θ and the deposit of scale·m·θ (any d, any order; cubic 2D has
    an unrolled path)."""
    n, d = X.shape
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    s0 = order + 1
    s1 = order + 1 if d > 1 else 1
    s2 = order + 1 if d > 2 else 1
    nx = gm[0]
    nxy = gm[0] * gm[1]
    fast2 = d == 2 and order == 3
    inv_len = 1.0 / length
    for k in range(n):
        bx = -1
        bz = -1
        if fast2:
            sx = (X[k, 0] - lo[0]) * inv_h[0]
            sz = (X[k, 1] - lo[1]) * inv_h[1]
            bx = _base(sx, nnodes[0], periodic[0], gs[0], gm[0])
            bz = _base(sz, nnodes[1], periodic[1], gs[1], gm[1])
        if bx >= 0 and bz >= 0:  # unrolled cubic 2D, stencil inside the array, no folding
            tx = sx - np.floor(sx)
            tz = sz - np.floor(sz)
            x0, x1, x2, x3 = _w(tx)
            d0, d1, d2, d3 = _dw(tx)
            zw = _w(tz)
            zd = _dw(tz)
            r = bz * nx + bx
            p = 0.0
            g0 = 0.0
            g1 = 0.0
            for b in range(4):
                f0 = P[r]
                f1 = P[r + 1]
                f2 = P[r + 2]
                f3 = P[r + 3]
                s = f0 * x0 + f1 * x1 + f2 * x2 + f3 * x3
                p += zw[b] * s
                g1 += zd[b] * s
                g0 += zw[b] * (f0 * d0 + f1 * d1 + f2 * d2 + f3 * d3)
                r += nx
            if not p > 0.0:
                status[0] = 2
                return k
            theta[k] += _increment(X, V, vmap, G, k, n, heat, cool, c2, length, inv_len,
                                   hperiodic, amp, h, p, g0 * inv_h[0], g1 * inv_h[1], 0.0)
            qk = scale * m[k] * theta[k]
            r = bz * nx + bx
            for zv in zw:
                c = qk * zv
                out[r] += c * x0
                out[r + 1] += c * x1
                out[r + 2] += c * x2
                out[r + 3] += c * x3
                r += nx
            continue
        if not _particle_stencil(X[k], d, lo, inv_h, order, nnodes, periodic, gs, gm, w, dw, loc):
            status[0] = 1
            return k
        p = 0.0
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
                    f = P[ob + loc[0, a]]
                    p += f * w[0, a] * wbc
                    g0 += f * dw[0, a] * wbc
                    g1 += f * w[0, a] * dbc
                    g2 += f * w[0, a] * bdc
        if not p > 0.0:
            status[0] = 2
            return k
        g0 *= inv_h[0]
        g1 = g1 * inv_h[1] if d > 1 else 0.0
        g2 = g2 * inv_h[2] if d > 2 else 0.0
        theta[k] += _increment(X, V, vmap, G, k, n, heat, cool, c2, length, inv_len, hperiodic,
                               amp, h, p, g0, g1, g2)
        qk = scale * m[k] * theta[k]
        for c in range(s2):
            wc = qk * w[2, c]
            oc = loc[2, c] * nxy
            for b in range(s1):
                wb = wc * w[1, b]
                ob = oc + loc[1, b] * nx
                for a in range(s0):
                    out[ob + loc[0, a]] += wb * w[0, a]
    return -1
