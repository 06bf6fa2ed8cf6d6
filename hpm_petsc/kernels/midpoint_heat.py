"""The midpoint heating substep (3.7) of stepping/base.py: a particle-only pass, no grid.

At the end of the drift of step n → n + 1 (X = X^{n+1}, V = v^{n+1/2}):

    X_mid = X − (Δt/2) V                       the mid-drift position (straight drift)
    P     = 1.5 π*_k^n − 0.5 π*_k^{n−1}        π* at t^{n+1/2} along the particle's path,
                                               from the values the gathers left (O(Δt²))
    θ_k  += Δt Q(X_mid, t^{n+1/2}) / P

Q = amp·[G_h − G_c], G = exp(−|X_mid − x_c|²/(2σ²)) with periodic distances.  The
exponentials are taken by numpy's vectorised exp between the two passes (`heat_exponents`
writes the arguments, `heat_update` uses the values): the compiled loop would call libm's
scalar exp, ~10× slower here.  The update also moves π*^n into the π*^{n−1} field for the
next step.  Returns −1 or the first particle with P ≤ 0 (nothing written for it).
"""
import numba
import numpy as np


@numba.njit(cache=True, fastmath={"contract", "nsz"})
def heat_exponents(X, V, vmap, back, heat, cool, inv2s2, length, periodic, out):
    """out[k] = −|X_k − back·V_k − heat|²/(2σ²), out[n + k] the same for `cool` (periodic
    distances); V_k's components vmap[a] go with position direction a."""
    n, d = X.shape
    inv_len = 1.0 / length
    for k in range(n):
        rh = 0.0
        rc = 0.0
        for a in range(d):
            x = X[k, a] - back * V[k, vmap[a]]
            dh = x - heat[a]
            dc = x - cool[a]
            if periodic[a]:
                dh -= length[a] * np.floor(dh * inv_len[a] + 0.5)
                dc -= length[a] * np.floor(dc * inv_len[a] + 0.5)
            rh += dh * dh
            rc += dc * dc
        out[k] = -rh * inv2s2
        out[n + k] = -rc * inv2s2


U = np.uint64


@numba.njit(inline="always", cache=True)
def _pair(x, z, h0, h1, c0, c1, p0, p1, L0, L1, i0, i1, inv2s2):
    """The two exponents at (x, z) (scalars only, so it inlines into a vectorised loop; a
    periodic direction has p = 1, the other p = 0)."""
    dh0 = x - h0
    dc0 = x - c0
    dh1 = z - h1
    dc1 = z - c1
    dh0 -= p0 * (L0 * np.floor(dh0 * i0 + 0.5))
    dc0 -= p0 * (L0 * np.floor(dc0 * i0 + 0.5))
    dh1 -= p1 * (L1 * np.floor(dh1 * i1 + 0.5))
    dc1 -= p1 * (L1 * np.floor(dc1 * i1 + 0.5))
    return -(dh0 * dh0 + dh1 * dh1) * inv2s2, -(dc0 * dc0 + dc1 * dc1) * inv2s2


@numba.njit(cache=True, fastmath={"contract", "nsz"})
def _exponents_2d_v2(Xf, Vf, back, h0, h1, c0, c1, p0, p1, L0, L1, inv2s2, oh, oc):
    """heat_exponents for d = 2, V (n, 2) with vmap [0, 1]: X and V flat (constant strides),
    the two outputs apart, so LLVM vectorises the loop."""
    i0, i1 = 1.0 / L0, 1.0 / L1
    for j in range(oh.shape[0]):
        k = U(j)
        oh[k], oc[k] = _pair(Xf[U(2) * k] - back * Vf[U(2) * k],
                             Xf[U(2) * k + U(1)] - back * Vf[U(2) * k + U(1)],
                             h0, h1, c0, c1, p0, p1, L0, L1, i0, i1, inv2s2)


@numba.njit(cache=True, fastmath={"contract", "nsz"})
def _exponents_2d_v3(Xf, Vf, back, h0, h1, c0, c1, p0, p1, L0, L1, inv2s2, oh, oc):
    """The same for the 2.5D slice: V (n, 3), vmap [0, 2].  A function of its own, not V's
    stride as an argument: with a run-time stride LLVM does not vectorise the loop."""
    i0, i1 = 1.0 / L0, 1.0 / L1
    for j in range(oh.shape[0]):
        k = U(j)
        oh[k], oc[k] = _pair(Xf[U(2) * k] - back * Vf[U(3) * k],
                             Xf[U(2) * k + U(1)] - back * Vf[U(3) * k + U(2)],
                             h0, h1, c0, c1, p0, p1, L0, L1, i0, i1, inv2s2)


def exponents(X, V, vmap, back, heat, cool, inv2s2, length, periodic, out):
    """heat_exponents (same arguments and results to an ulp): the vectorised 2D kernels for
    C-contiguous X (n, 2) with V (n, 2) and vmap [0, 1], or V (n, 3) and vmap [0, 2] (the
    slice); heat_exponents otherwise."""
    n = X.shape[0]
    vm = tuple(int(v) for v in vmap)
    kernel = {(2, (0, 1)): _exponents_2d_v2, (3, (0, 2)): _exponents_2d_v3}.get(
        (V.shape[1], vm)) if X.ndim == 2 and X.shape[1] == 2 else None
    if (kernel is None or not (X.flags.c_contiguous and V.flags.c_contiguous)
            or V.shape[0] != n or out.shape[0] != 2 * n):
        heat_exponents(X, V, vmap, back, heat, cool, inv2s2, length, periodic, out)
        return
    kernel(X.reshape(-1), V.reshape(-1), float(back), float(heat[0]), float(heat[1]),
           float(cool[0]), float(cool[1]), float(periodic[0] != 0), float(periodic[1] != 0),
           float(length[0]), float(length[1]), float(inv2s2), out[:n], out[n:])


@numba.njit(cache=True, fastmath={"contract", "nsz"})
def heat_update(theta, G, pi_now, pi_prev, amp):
    """θ_k += amp (G_h − G_c)/(1.5 π_now − 0.5 π_prev); π_prev ← π_now."""
    n = theta.shape[0]
    for k in range(n):
        p = 1.5 * pi_now[k] - 0.5 * pi_prev[k]
        if not p > 0.0:
            return k
        theta[k] += amp * (G[k] - G[n + k]) / p
        pi_prev[k] = pi_now[k]
    return -1


def composed_deposit_heated(deposit):
    """deposit_heated (cubic2d.deposit_heated's contract) composed of heat_update, q = mθ·scale
    and `deposit`: for the kernel sets without a fused one.  q: a buffer of n entries; runs
    (the cell runs of a kernel set with them) is not used: the gather finds its own."""
    def deposit_heated(X, mass, theta, scale, G, pi_now, pi_prev, amp, lo, inv_h, order,
                       nnodes, periodic, gs, gm, out, q, runs=None):
        n = X.shape[0]
        if G.shape[0] == 2 * n and pi_now.shape[0] == n and pi_prev.shape[0] == n:
            k = heat_update(theta, G, pi_now, pi_prev, amp)
            if k >= 0:
                return k
        np.multiply(mass, theta, out=q)
        if scale != 1.0:
            q *= scale
        return deposit(X, q, lo, inv_h, order, nnodes, periodic, gs, gm, out)
    return deposit_heated
