"""Fast paths for the paper's configuration: cubic B-splines in d = 2 (the vertical slice).

Same contract as particle_mesh.py (same arguments, −1 or the first bad particle; `order` is
accepted for a uniform signature and ignored: these kernels are cubic).  A particle whose
4×4 stencil lies inside the local array without wall folding takes the unrolled path; any
other (near a wall, or suspect) goes through the generic per-particle code, which folds and
bounds-checks.  The fast-path test is two float comparisons per direction against a range
computed once per call (`_fast_range`; false for NaN/inf), and the fast path indexes with
unsigned integers, which it has proven to lie inside the array: no negative-index wraparound
code in the inner loops (≈ 1.6× on the deposit, 1.25× on the gather; the same arithmetic).
The unrolled loops are compiled with FMA contraction only (never the full fastmath, which
would assume no NaN/inf and break the checks).
"""
import numba
import numpy as np

from .bspline import SIXTH
from .bspline import cubic_dweights as _dw
from .bspline import cubic_weights as _w
from .particle_mesh import _particle_stencil, _wants_kick

FAST = {"contract", "nsz"}  # FMA contraction; NaN/inf semantics kept
U = np.uint64  # fast-path indices: unsigned, so no negative-index wraparound code


@numba.njit(inline="always", cache=True)
def _fast_range(nn, per, gs, gm):
    """[lo, hi): the grid coordinates s whose 4 nodes floor(s) − 1 … floor(s) + 2 lie inside
    the local array (first local index gs, gm nodes) and, without periodicity, inside the
    nn nodes with no wall folding.  s in it ⇒ 0 ≤ floor(s) − 1 − gs ≤ gm − 4; a NaN or inf
    s is never in it (the comparisons are false)."""
    lo = 1.0 + gs
    hi = gm + gs - 2.0
    if per == 0:
        lo = max(lo, 1.0)
        hi = min(hi, nn - 2.0)
    return lo, hi


@numba.njit(inline="always", cache=True)
def _first(s, off):
    """Local index (unsigned) of the first of the 4 nodes of s, off = 1 + gs (s in range)."""
    return U(int(np.floor(s)) - off)


@numba.njit(inline="always", cache=True)
def _check_size(arr, gm):
    if arr.shape[0] < gm[0] * gm[1] * gm[2]:
        raise ValueError("particle-mesh kernel: grid array smaller than the local grid")


@numba.njit(cache=True, fastmath=FAST)
def deposit(X, q, lo, inv_h, order, nnodes, periodic, gs, gm, out):
    """out[i] += Σ_k q_k ψ_i(X_k) (cubic, d = 2)."""
    e = np.zeros(0)
    return deposit_heated(X, q, e, 1.0, e, e, e, 0.0, lo, inv_h, order, nnodes, periodic, gs,
                          gm, out, e)


@numba.njit(cache=True, fastmath=FAST)
def deposit_heated(X, mass, theta, scale, G, pi_now, pi_prev, amp, lo, inv_h, order, nnodes,
                   periodic, gs, gm, out, q):
    """The midpoint heating's θ update fused into the deposit (one pass over the particles):

        with G of 2n entries:  P = 1.5 π_now − 0.5 π_prev,  θ_k += amp (G_k − G_{n+k})/P,
                               π_prev ← π_now          (kernels/midpoint_heat.heat_update)
        then                   out[i] += Σ_k (m_k θ_k)·scale ψ_i(X_k)   (deposit, q = mθ·scale)

    G empty: the deposit of m θ·scale alone; θ empty too: of m itself (`deposit`).  Returns −1
    or the first bad particle k: P ≤ 0 (nothing written for it) or off the local grid (θ
    updated, nothing deposited).  q is not used (the composed generic version's buffer).
    The per-particle work stays in this one loop: a helper taking the arrays, called per
    particle, costs numba's reference counting on every call (10× here)."""
    n = X.shape[0]
    _check_size(out, gm)
    by_theta = theta.shape[0] == n
    heat = by_theta and G.shape[0] == 2 * n and pi_now.shape[0] == n and pi_prev.shape[0] == n
    nx = gm[0]
    ax, bx = _fast_range(nnodes[0], periodic[0], gs[0], gm[0])
    az, bz = _fast_range(nnodes[1], periodic[1], gs[1], gm[1])
    ox, oz, unx = 1 + gs[0], 1 + gs[1], U(nx)
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    for k in range(n):
        qk = mass[k]
        if by_theta:
            th = theta[k]
            if heat:
                p = 1.5 * pi_now[k] - 0.5 * pi_prev[k]
                if not p > 0.0:
                    return k
                th += amp * (G[k] - G[n + k]) / p
                theta[k] = th
                pi_prev[k] = pi_now[k]
            qk = qk * th * scale
        sx = (X[k, 0] - lo[0]) * inv_h[0]
        sz = (X[k, 1] - lo[1]) * inv_h[1]
        if sx >= ax and sx < bx and sz >= az and sz < bz:
            x0, x1, x2, x3 = _w(sx - np.floor(sx))
            z0, z1, z2, z3 = _w(sz - np.floor(sz))
            r = _first(sz, oz) * unx + _first(sx, ox)
            for zw in (z0, z1, z2, z3):
                c = qk * zw
                out[r] += c * x0
                out[r + U(1)] += c * x1
                out[r + U(2)] += c * x2
                out[r + U(3)] += c * x3
                r += unx
        else:
            if not _particle_stencil(X[k], 2, lo, inv_h, 3, nnodes, periodic, gs, gm, w, dw, loc):
                return k
            for b in range(4):
                c = qk * w[1, b]
                row = loc[1, b] * nx
                for a in range(4):
                    out[row + loc[0, a]] += c * w[0, a]
    return -1


REDUCE = FAST | {"reassoc"}  # a cell's 16 sums over its particles, vectorised


@numba.njit(inline="always", cache=True, fastmath=FAST)
def _heat_ok(pi_now, pi_prev, k0, k1):
    """True if the extrapolated π* 1.5 π_now − 0.5 π_prev is positive for k0 … k1 − 1."""
    bad = 0
    for j in range(k0, k1):
        k = U(j)
        bad += 0 if 1.5 * pi_now[k] - 0.5 * pi_prev[k] > 0.0 else 1
    return bad == 0


@numba.njit(inline="always", cache=True, fastmath=FAST)
def _run_heat(theta, G, pi_now, pi_prev, n, k0, k1, amp):
    """deposit_heated's θ update for k0 … k1 − 1 (P > 0 checked by _heat_ok), vectorised."""
    un = U(n)
    for j in range(k0, k1):
        k = U(j)
        p = 1.5 * pi_now[k] - 0.5 * pi_prev[k]
        theta[k] += amp * (G[k] - G[un + k]) / p
        pi_prev[k] = pi_now[k]


@numba.njit(inline="always", cache=True, fastmath=FAST)
def _weighted(m0, m1, m2, m3):
    """Σ_i W_ai m_i for a = 0 … 3, W_ai the coefficient of t^i in the cubic weight w_a
    (the transpose of _monomial): the weights' sums from the moments Σ q t^i."""
    return ((m0 - m3 + 3.0 * (m2 - m1)) * SIXTH, (4.0 * m0 - 6.0 * m2 + 3.0 * m3) * SIXTH,
            (m0 + 3.0 * (m1 + m2 - m3)) * SIXTH, m3 * SIXTH)


@numba.njit(inline="always", cache=True, fastmath=REDUCE)
def _run_sums(Xf, mass, theta, scale, k0, k1, lo0, lo1, ih0, ih1):
    """Σ_k q_k ψ_a(x_k) ψ_b(z_k), q = m θ·scale, over k0 … k1 − 1 (one cell), as 16 numbers
    (b-major): the deposit of a run of particles.  The loop sums the 16 moments
    Σ q t_x^i t_z^j (vectorised, the sums reassociated; ≈ 30 flops a particle, not the
    weights' 50), and the 16 node sums follow from them once per run (_weighted)."""
    m00 = m01 = m02 = m03 = m10 = m11 = m12 = m13 = 0.0
    m20 = m21 = m22 = m23 = m30 = m31 = m32 = m33 = 0.0
    for j in range(k0, k1):
        k = U(j)
        sx = (Xf[U(2) * k] - lo0) * ih0
        sz = (Xf[U(2) * k + U(1)] - lo1) * ih1
        tx = sx - np.floor(sx)
        tz = sz - np.floor(sz)
        tx2 = tx * tx
        tx3 = tx2 * tx
        q0 = mass[k] * theta[k] * scale
        q1 = q0 * tz
        q2 = q1 * tz
        q3 = q2 * tz
        m00 += q0  # m_ji = Σ q t_x^i t_z^j
        m01 += q0 * tx
        m02 += q0 * tx2
        m03 += q0 * tx3
        m10 += q1
        m11 += q1 * tx
        m12 += q1 * tx2
        m13 += q1 * tx3
        m20 += q2
        m21 += q2 * tx
        m22 += q2 * tx2
        m23 += q2 * tx3
        m30 += q3
        m31 += q3 * tx
        m32 += q3 * tx2
        m33 += q3 * tx3
    u00, u01, u02, u03 = _weighted(m00, m01, m02, m03)  # u_ja = Σ_k q t_z^j w_a(t_x)
    u10, u11, u12, u13 = _weighted(m10, m11, m12, m13)
    u20, u21, u22, u23 = _weighted(m20, m21, m22, m23)
    u30, u31, u32, u33 = _weighted(m30, m31, m32, m33)
    s00, s10, s20, s30 = _weighted(u00, u10, u20, u30)  # s_ba = Σ_k q w_b(t_z) w_a(t_x)
    s01, s11, s21, s31 = _weighted(u01, u11, u21, u31)
    s02, s12, s22, s32 = _weighted(u02, u12, u22, u32)
    s03, s13, s23, s33 = _weighted(u03, u13, u23, u33)
    return (s00, s01, s02, s03, s10, s11, s12, s13, s20, s21, s22, s23, s30, s31, s32, s33)


@numba.njit(cache=True, fastmath=FAST)
def cell_runs(X, lo, inv_h, order, nnodes, periodic, gs, gm, key, starts):
    """The runs of consecutive particles in one cell, for deposit_cells and gather_cells:
    key[k] (int32) = the local index of the first of particle k's 16 stencil nodes when its
    stencil lies in the fast ranges (`_fast_range`: a function of its cell only), −1 or −2
    otherwise (alternating, so that such a particle — near a wall, off the local array, not
    finite — is a run of its own); starts[i] = the first particle of run i, starts[m] = n.
    Returns m.  Two passes, both without branches: the keys (vectorised) and the run starts
    (a compaction).  key of n entries, starts of n + 1."""
    n = X.shape[0]
    if X.shape[1] != 2 or key.shape[0] < n or starts.shape[0] < n + 1 or \
            gm[0] * gm[1] >= 2 ** 31:
        raise ValueError("cell_runs: X must be (n, 2), key of n entries, starts of n + 1, "
                         "the local grid below 2**31 nodes")
    ax, bx = _fast_range(nnodes[0], periodic[0], gs[0], gm[0])
    az, bz = _fast_range(nnodes[1], periodic[1], gs[1], gm[1])
    ox, oz, nx = 1 + gs[0], 1 + gs[1], gm[0]
    lo0, lo1, ih0, ih1 = lo[0], lo[1], inv_h[0], inv_h[1]
    Xf = X.reshape(-1)
    for j in range(n):
        k = U(j)
        sx = (Xf[U(2) * k] - lo0) * ih0
        sz = (Xf[U(2) * k + U(1)] - lo1) * ih1
        fast = (sx >= ax) & (sx < bx) & (sz >= az) & (sz < bz)
        c = (int(np.floor(sz)) - oz) * nx + (int(np.floor(sx)) - ox)
        key[k] = np.int32(c if fast else -1 - (j & 1))
    return _run_starts(key, starts, n)


@numba.njit(inline="always", cache=True)
def _run_starts(key, starts, n):
    """starts[i] = the first particle of run i (a run: consecutive equal keys), starts[m] = n;
    returns m.  A compaction without branches (cell_runs, cubic3d.cell_runs3)."""
    m = 0
    if n > 0:
        starts[0] = 0
        m = 1
    for j in range(1, n):
        starts[m] = j
        m += 1 if key[j] != key[j - 1] else 0
    starts[m] = n
    return m


@numba.njit(inline="always", cache=True)
def _run_bounds(key, starts, i, n, rmax):
    """Run i's particles k … e − 1 and the first stencil node r of its cell (−1: not a fast
    run), checked: runs that do not lie in 0 … n or a node past rmax raise (the kernels
    never index outside their arrays, whatever runs they are given)."""
    k = starts[i]
    e = starts[i + 1]
    if not (0 <= k and k < e and e <= n):
        raise ValueError("cell runs do not describe these particles")
    r = key[k]
    if r > rmax:
        raise ValueError("cell runs do not describe this grid")
    return k, e, r


@numba.njit(cache=True, fastmath=REDUCE)
def _deposit_runs(X, mass, theta, scale, G, pi_now, pi_prev, amp, heat, lo, inv_h, order,
                  nnodes, periodic, gs, gm, out, q, key, starts, m):
    """out[i] += Σ_k m_k θ_k·scale ψ_i(X_k) over the runs, with the midpoint heating's θ
    update first when `heat`: a run's check that every P > 0 and its θ update (vectorised;
    bit for bit deposit_heated's: the reassociation allowed here has no sum to reorder in
    them — tested), then its 16 sums in one vectorised loop (_run_sums, reassociated) and its
    cell's 16 nodes written once.  Particles of no fast run, and those of a run holding a
    P ≤ 0, go one by one through deposit_heated (checked).  Returns −1 or the first particle
    off the local grid or with P ≤ 0 (nothing written for it)."""
    n = X.shape[0]
    unx = U(gm[0])
    rmax = (gm[1] - 4) * gm[0] + gm[0] - 4
    lo0, lo1, ih0, ih1 = lo[0], lo[1], inv_h[0], inv_h[1]
    Xf = X.reshape(-1)
    g2 = np.zeros(2)
    e0 = np.zeros(0)
    for i in range(m):
        k, e, r = _run_bounds(key, starts, i, n, rmax)
        if r >= 0 and (not heat or _heat_ok(pi_now, pi_prev, k, e)):
            if heat:
                _run_heat(theta, G, pi_now, pi_prev, n, k, e, amp)
            S = _run_sums(Xf, mass, theta, scale, k, e, lo0, lo1, ih0, ih1)
            ur = U(r)
            for b in range(4):
                out[ur] += S[4 * b]
                out[ur + U(1)] += S[4 * b + 1]
                out[ur + U(2)] += S[4 * b + 2]
                out[ur + U(3)] += S[4 * b + 3]
                ur += unx
            continue
        for j in range(k, e):  # one by one: checked, the first bad one reported
            if heat:
                g2[0] = G[j]
                g2[1] = G[n + j]
                bad = deposit_heated(X[j:j + 1], mass[j:j + 1], theta[j:j + 1], scale, g2,
                                     pi_now[j:j + 1], pi_prev[j:j + 1], amp, lo, inv_h, order,
                                     nnodes, periodic, gs, gm, out, q)
            else:
                bad = deposit_heated(X[j:j + 1], mass[j:j + 1], theta[j:j + 1], scale, e0, e0,
                                     e0, 0.0, lo, inv_h, order, nnodes, periodic, gs, gm, out,
                                     q)
            if bad >= 0:
                return j
    return -1


@numba.njit(cache=True, fastmath=FAST)
def deposit_cells(X, mass, theta, scale, G, pi_now, pi_prev, amp, lo, inv_h, order, nnodes,
                  periodic, gs, gm, out, q, key, starts, m):
    """deposit_heated (same contract; the deposit's sums in another order) over the runs of
    cell_runs (_deposit_runs: one pass, the heating's θ update run by run with the run's
    deposit).  X C-contiguous (n, 2), θ of n entries (`deposit_mass_theta` checks)."""
    n = X.shape[0]
    if X.shape[1] != 2 or theta.shape[0] != n or mass.shape[0] != n or key.shape[0] < n:
        raise ValueError("deposit_cells: X must be (n, 2), mass, theta and key of n")
    _check_size(out, gm)
    heat = G.shape[0] == 2 * n and pi_now.shape[0] == n and pi_prev.shape[0] == n
    return _deposit_runs(X, mass, theta, scale, G, pi_now, pi_prev, amp, heat, lo, inv_h,
                         order, nnodes, periodic, gs, gm, out, q, key, starts, m)


class CellRuns:
    """Buffers for cell_runs and the particle array they were computed for.  The force
    evaluation (physics/hpm.py) computes them in its deposit and uses them again in its
    gather, at the same positions; `forget` after that."""

    def __init__(self, finder=None):
        self.finder = finder or cell_runs  # cell_runs (d = 2) or cubic3d.cell_runs3
        self.key = np.empty(0, dtype=np.int32)
        self.starts = np.zeros(1, dtype=np.int64)
        self.m = 0
        self._tag = None

    def compute(self, X, lo, inv_h, order, nnodes, periodic, gs, gm):
        n = X.shape[0]
        if self.key.shape[0] < n:
            self.key = np.empty(n, dtype=np.int32)
            self.starts = np.empty(n + 1, dtype=np.int64)
        self.m = self.finder(X, lo, inv_h, order, nnodes, periodic, gs, gm, self.key,
                             self.starts)
        self._tag = (X.ctypes.data, n, gm.tobytes())
        return self

    def describe(self, X, gm):
        """True if computed for this array (same memory, count and local grid) since the
        last `forget`."""
        return self._tag == (X.ctypes.data, X.shape[0], gm.tobytes())

    def forget(self):
        self._tag = None


_RUNS = CellRuns()  # the kernels' own, when the caller brings none


def _runs_for(X, runs, geometry, reuse, own=_RUNS):
    """`runs` if `reuse` and they describe X, else runs computed now (into `runs`, or into
    the kernels' own `own` when the caller brings none)."""
    if runs is None:
        runs = own
    elif reuse and runs.describe(X, geometry[-1]):
        return runs
    return runs.compute(X, *geometry)


def deposit_runs(X, mass, theta, scale, G, pi_now, pi_prev, amp, lo, inv_h, order, nnodes,
                 periodic, gs, gm, out, q):
    """deposit_cells over freshly computed runs (deposit_heated's contract)."""
    r = _runs_for(X, None, (lo, inv_h, order, nnodes, periodic, gs, gm), False)
    return deposit_cells(X, mass, theta, scale, G, pi_now, pi_prev, amp, lo, inv_h, order,
                         nnodes, periodic, gs, gm, out, q, r.key, r.starts, r.m)


def deposit_mass_theta(X, mass, theta, scale, G, pi_now, pi_prev, amp, lo, inv_h, order,
                       nnodes, periodic, gs, gm, out, q, runs=None):
    """deposit_heated's entry in the kernel set: deposit_cells on the swarm's C-contiguous
    (n, 2) X with θ, deposit_heated otherwise.  runs: a CellRuns to compute the runs into
    (for the gather that follows at the same positions)."""
    n = X.shape[0]
    if X.flags.c_contiguous and X.ndim == 2 and X.shape[1] == 2 and theta.shape[0] == n:
        r = _runs_for(X, runs, (lo, inv_h, order, nnodes, periodic, gs, gm), False)
        return deposit_cells(X, mass, theta, scale, G, pi_now, pi_prev, amp, lo, inv_h,
                             order, nnodes, periodic, gs, gm, out, q, r.key, r.starts, r.m)
    return deposit_heated(X, mass, theta, scale, G, pi_now, pi_prev, amp, lo, inv_h, order,
                          nnodes, periodic, gs, gm, out, q)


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
    _check_size(field, gm)
    nx = gm[0]
    ax, bx = _fast_range(nnodes[0], periodic[0], gs[0], gm[0])
    az, bz = _fast_range(nnodes[1], periodic[1], gs[1], gm[1])
    ox, oz, unx = 1 + gs[0], 1 + gs[1], U(nx)
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    for k in range(n):
        sx = (X[k, 0] - lo[0]) * inv_h[0]
        sz = (X[k, 1] - lo[1]) * inv_h[1]
        gx = 0.0
        gz = 0.0
        v = 0.0
        if sx >= ax and sx < bx and sz >= az and sz < bz:
            tx = sx - np.floor(sx)
            tz = sz - np.floor(sz)
            x0, x1, x2, x3 = _w(tx)
            d0, d1, d2, d3 = _dw(tx)
            zw = _w(tz)
            zd = _dw(tz)
            r = _first(sz, oz) * unx + _first(sx, ox)
            for b in range(4):
                f0 = field[r]
                f1 = field[r + U(1)]
                f2 = field[r + U(2)]
                f3 = field[r + U(3)]
                sw = f0 * x0 + f1 * x1 + f2 * x2 + f3 * x3
                gx += zw[b] * (f0 * d0 + f1 * d1 + f2 * d2 + f3 * d3)
                gz += zd[b] * sw
                v += zw[b] * sw
                r += unx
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

@numba.njit(inline="always", cache=True, fastmath=FAST)
def _monomial(f0, f1, f2, f3):
    """The coefficients of 1, t, t², t³ in Σ_a f_a w_a(t), w_a the cubic weights of
    bspline.stencil: w0 = (1 − t)³/6, w1 = (3t³ − 6t² + 4)/6, w2 = (−3t³ + 3t² + 3t + 1)/6,
    w3 = t³/6."""
    return ((f0 + 4.0 * f1 + f2) * SIXTH, (f2 - f0) * 0.5, (f0 - 2.0 * f1 + f2) * 0.5,
            (f3 - f0 + 3.0 * (f1 - f2)) * SIXTH)


@numba.njit(inline="always", cache=True, fastmath=FAST)
def _run_gather(Xf, theta, field, k0, k1, r, unx, lo0, lo1, ih0, ih1, g, Af, val, want):
    """accelerations_value's fast path for the particles k0 … k1 − 1, all in the cell whose
    4×4 stencil starts at local index r.  On one cell π*(x, z) = Σ_ba f_ba w_a(t_x) w_b(t_z)
    is a bicubic polynomial: its 16 coefficients c_ji (of t_x^i t_z^j) are formed once per
    run, and each particle evaluates it and its two derivatives by Horner's rule (≈ 40
    flops, half of the weights' form; equal to it to ≈ 1e-15 of the field).  The loop over
    the particles has no indirect access, so LLVM vectorises it (AVX2 here).  Xf, Af: X and
    A of shape (n, 2) seen flat (constant stride 2); val gets the values when `want`."""
    r1 = r + unx
    r2 = r1 + unx
    r3 = r2 + unx
    a00, a01, a02, a03 = _monomial(field[r], field[r + U(1)], field[r + U(2)], field[r + U(3)])
    a10, a11, a12, a13 = _monomial(field[r1], field[r1 + U(1)], field[r1 + U(2)],
                                   field[r1 + U(3)])
    a20, a21, a22, a23 = _monomial(field[r2], field[r2 + U(1)], field[r2 + U(2)],
                                   field[r2 + U(3)])
    a30, a31, a32, a33 = _monomial(field[r3], field[r3 + U(1)], field[r3 + U(2)],
                                   field[r3 + U(3)])
    c00, c10, c20, c30 = _monomial(a00, a10, a20, a30)  # c_ji: t_x^i t_z^j
    c01, c11, c21, c31 = _monomial(a01, a11, a21, a31)
    c02, c12, c22, c32 = _monomial(a02, a12, a22, a32)
    c03, c13, c23, c33 = _monomial(a03, a13, a23, a33)
    e20, e21, e22, e23 = 2.0 * c20, 2.0 * c21, 2.0 * c22, 2.0 * c23  # of ∂/∂t_z
    e30, e31, e32, e33 = 3.0 * c30, 3.0 * c31, 3.0 * c32, 3.0 * c33
    for j in range(k0, k1):
        k = U(j)
        sx = (Xf[U(2) * k] - lo0) * ih0
        sz = (Xf[U(2) * k + U(1)] - lo1) * ih1
        tx = sx - np.floor(sx)
        tz = sz - np.floor(sz)
        p0 = c00 + tz * (c10 + tz * (c20 + tz * c30))  # the coefficient of t_x^i
        p1 = c01 + tz * (c11 + tz * (c21 + tz * c31))
        p2 = c02 + tz * (c12 + tz * (c22 + tz * c32))
        p3 = c03 + tz * (c13 + tz * (c23 + tz * c33))
        q0 = c10 + tz * (e20 + tz * e30)  # and of its t_z derivative
        q1 = c11 + tz * (e21 + tz * e31)
        q2 = c12 + tz * (e22 + tz * e32)
        q3 = c13 + tz * (e23 + tz * e33)
        th = theta[k]
        Af[U(2) * k] = -th * (p1 + tx * (2.0 * p2 + 3.0 * tx * p3)) * ih0
        Af[U(2) * k + U(1)] = -th * (q0 + tx * (q1 + tx * (q2 + tx * q3))) * ih1 - g
        if want:
            val[k] = p0 + tx * (p1 + tx * (p2 + tx * p3))


@numba.njit(inline="always", cache=True, fastmath=FAST)
def _run_kick2(Vf, Af, h, k0, k1):
    """The closing kick V += h·A for k0 … k1 − 1, V and A (n, 2) seen flat: vectorised."""
    for j in range(U(2) * U(k0), U(2) * U(k1)):
        Vf[j] += h * Af[j]


@numba.njit(cache=True, fastmath=FAST)
def gather_cells(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A, val, V,
                 h, vmap, Vf, key, starts, m):
    """accelerations_value (same contract and results to an ulp) over the runs of cell_runs:
    a run's particles share its cell's 16 field values in the vectorised _run_gather;
    particles of no fast run take accelerations_value's checked path one by one.  ≈ 2×
    faster than accelerations_value on particles sorted by cell (Particles.sort_by_cell), as
    fast on unsorted ones.  X, A: C-contiguous (n, 2); Vf: V seen flat when V is (n, 2) with
    vmap (0, 1) (its kick is then vectorised too), else empty (`gather` checks)."""
    n = X.shape[0]
    if X.shape[1] != 2 or A.shape[0] != n or A.shape[1] != 2 or theta.shape[0] < n or \
            key.shape[0] < n:
        raise ValueError("gather_cells: X, A must be (n, 2), theta and key of n")
    want = val.shape[0] == n
    kick = _wants_kick(V, vmap, n, 2)
    flat_kick = kick and Vf.shape[0] == 2 * n and V.shape[1] == 2 and vmap[0] == 0 and \
        vmap[1] == 1
    _check_size(field, gm)
    unx = U(gm[0])
    rmax = (gm[1] - 4) * gm[0] + gm[0] - 4
    lo0, lo1, ih0, ih1 = lo[0], lo[1], inv_h[0], inv_h[1]
    Xf = X.reshape(-1)
    Af = A.reshape(-1)
    for i in range(m):
        k, e, r = _run_bounds(key, starts, i, n, rmax)
        if r >= 0:
            _run_gather(Xf, theta, field, k, e, U(r), unx, lo0, lo1, ih0, ih1, g, Af, val, want)
        else:  # near a wall, outside the local array or not finite: one by one, checked
            for j in range(k, e):
                if accelerations_value(X[j:j + 1], field, theta[j:j + 1], g, lo, inv_h, order,
                                       nnodes, periodic, gs, gm, A[j:j + 1],
                                       val[j:j + 1] if want else val[:0], V[:0], 0.0,
                                       vmap) >= 0:
                    return j
        if flat_kick:
            _run_kick2(Vf, Af, h, k, e)
        elif kick:
            for j in range(k, e):
                V[j, vmap[0]] += h * A[j, 0]
                V[j, vmap[1]] += h * A[j, 1]
    return -1


_NO_FLAT = np.zeros(0)


def accelerations_runs(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A,
                       val, V, h, vmap, runs=None):
    """gather_cells over runs computed here, or over `runs` (a CellRuns) if they describe X
    (the deposit of the same force evaluation computed them).  X, A: C-contiguous (n, 2).
    Values are written only when val has n entries (nothing is stored for nobody)."""
    n = X.shape[0]
    flat = V.shape == (n, 2) and V.flags.c_contiguous and vmap.shape[0] == 2
    Vf = V.reshape(-1) if flat else _NO_FLAT
    r = _runs_for(X, runs, (lo, inv_h, order, nnodes, periodic, gs, gm), True)
    return gather_cells(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A,
                        val if val.shape[0] == n else _NO_FLAT, V, h, vmap, Vf, r.key,
                        r.starts, r.m)


def gather(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A, val, V, h, vmap,
           runs=None):
    """accelerations_value's entry in the kernel set: accelerations_runs on C-contiguous X and
    A (the swarm's fields), accelerations_value otherwise."""
    if X.flags.c_contiguous and A.flags.c_contiguous and X.ndim == 2 and X.shape[1] == 2:
        return accelerations_runs(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs,
                                  gm, A, val, V, h, vmap, runs)
    return accelerations_value(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm,
                               A, val, V, h, vmap)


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
    _check_size(field, gm)
    nx = gm[0]
    ax, bx = _fast_range(nnodes[0], periodic[0], gs[0], gm[0])
    az, bz = _fast_range(nnodes[1], periodic[1], gs[1], gm[1])
    ox, oz, unx = 1 + gs[0], 1 + gs[1], U(nx)
    w = np.zeros((3, 4))
    dw = np.zeros((3, 4))
    loc = np.zeros((3, 4), dtype=np.int64)
    for k in range(n):
        sx = (X[k, 0] - lo[0]) * inv_h[0]
        sz = (X[k, 1] - lo[1]) * inv_h[1]
        v = 0.0
        if sx >= ax and sx < bx and sz >= az and sz < bz:
            x0, x1, x2, x3 = _w(sx - np.floor(sx))
            zw = _w(sz - np.floor(sz))
            r = _first(sz, oz) * unx + _first(sx, ox)
            for b in range(4):
                v += zw[b] * (field[r] * x0 + field[r + U(1)] * x1 + field[r + U(2)] * x2
                              + field[r + U(3)] * x3)
                r += unx
        else:
            if not _particle_stencil(X[k], 2, lo, inv_h, 3, nnodes, periodic, gs, gm, w, dw, loc):
                return k
            for b in range(4):
                row = loc[1, b] * nx
                for a in range(4):
                    v += field[row + loc[0, a]] * w[0, a] * w[1, b]
        val[k] = v
    return -1
