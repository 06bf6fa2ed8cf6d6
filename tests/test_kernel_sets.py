"""`kernel_set(dim, order)`: one signature per role, the fast (unrolled cubic) sets agree with
the generic kernels, the generic kernels agree with a dense numpy reference of the folded
B-splines, second_z is the second Z-derivative of the interpolant, deposits conserve charge,
and a particle outside the grid / the local array / non-finite is reported and not written.

Plain numpy arrays laid out like a DMDA's ghosted local vector (stencil width 2); no PETSc and
no rank dependence, so the file also passes under mpiexec.
"""
import itertools

import numpy as np
import pytest

from hpm_petsc.kernels import (GENERIC, KernelSet, cubic1d, cubic2d, cubic3d,
                               generic_kernel_set, kernel_set, particle_mesh)

LO = np.array([-0.3, 0.2, 1.0])
LEN = np.array([2 * np.pi, 1.5, 0.7])
G = 9.81
WIDTH = 2  # DMDA stencil width (grid.STENCIL_WIDTH)

CONFIGS = {
    1: [([16], [0]), ([16], [1])],
    2: [([12, 9], [1, 0]), ([9, 10], [0, 1]), ([10, 8], [0, 0])],
    3: [([8, 6, 9], [1, 1, 0]), ([7, 8, 6], [0, 1, 0]), ([6, 7, 8], [1, 0, 1])],
}
CASES = [(d, order, cells, per) for d in (1, 2, 3) for order in (1, 2, 3)
         for cells, per in CONFIGS[d]]
CASE_IDS = [f"d{d}-p{o}-{'x'.join(map(str, c))}-per{''.join(map(str, p))}"
            for d, o, c, p in CASES]
WALL_Z = [c for c in CASES if c[3][-1] == 0]
WALL_Z_IDS = [i for c, i in zip(CASES, CASE_IDS) if c[3][-1] == 0]


# -- geometry and a ghosted local array like a DMDA's -------------------------------------
class Geo:
    def __init__(self, cells, periodic, order, owned=None):
        d = self.d = len(cells)
        self.order = order
        self.lo = LO[:d].copy()
        self.hi = self.lo + LEN[:d]
        self.cells = np.array(cells, dtype=np.int64)
        self.periodic = np.array(periodic, dtype=np.int64)
        self.nnodes = np.where(self.periodic, self.cells, self.cells + 1).astype(np.int64)
        self.h = (self.hi - self.lo) / self.cells
        self.inv_h = 1.0 / self.h  # as grid.Grid does
        self.gs = np.zeros(3, dtype=np.int64)
        self.gm = np.ones(3, dtype=np.int64)
        self.owned = owned or [(0, n) for n in self.nnodes]
        for a, (s, e) in enumerate(self.owned):
            if self.periodic[a]:
                gs, ge = s - WIDTH, e + WIDTH
            else:
                gs, ge = max(0, s - WIDTH), min(self.nnodes[a], e + WIDTH)
            self.gs[a], self.gm[a] = gs, ge - gs
        nn3 = list(self.nnodes) + [1] * (3 - d)
        self.gshape = tuple(reversed(nn3))  # global array (z, y, x), padded to 3D
        self.index = np.ix_(*[(self.gs[a] + np.arange(self.gm[a])) % nn3[a]
                              for a in (2, 1, 0)])

    @property
    def args(self):
        return (self.lo, self.inv_h, self.order, self.nnodes, self.periodic, self.gs, self.gm)

    def size(self):
        return int(np.prod(self.gm))

    def local(self, F):
        """Ghosted local array (flat, x fastest) of a global field F (z, y, x), read-only as
        the engine's (Vec.getArray(readonly=True)): the kernels then run the specialisation the
        warm-up compiled, not a second one for writable fields."""
        return readonly(np.ascontiguousarray(F.reshape(self.gshape)[self.index]).ravel())

    def to_global(self, loc):
        """Sum a ghosted local array onto the global nodes (periodic ghosts onto owners)."""
        out = np.zeros(self.gshape)
        np.add.at(out, self.index, loc.reshape(tuple(reversed(self.gm))))
        return out

    def coords(self, a):
        return self.lo[a] + self.h[a] * np.arange(self.nnodes[a])

    def s(self, X, a):
        """Grid coordinate as the kernels compute it (upper-wall rounding clamp included)."""
        s = (X[:, a] - self.lo[a]) * self.inv_h[a]
        if not self.periodic[a]:
            top = self.nnodes[a] - 1
            s = np.where((s > top) & (s <= top * (1 + 1e-12)), float(top), s)
        return s


# -- dense reference: centred cardinal B-splines, folded at walls, wrapped when periodic ----
def bspline(u, order, deriv):
    """B_p^(deriv)(u); pieces on half-open intervals, as the kernels' floor conventions."""
    if order == 1:
        pieces = [((-1, 0), [1 + u, 1, 0]), ((0, 1), [1 - u, -1, 0])]
    elif order == 2:
        pieces = [((-1.5, -0.5), [0.5 * (1.5 + u) ** 2, 1.5 + u, 1]),
                  ((-0.5, 0.5), [0.75 - u * u, -2 * u, -2]),
                  ((0.5, 1.5), [0.5 * (1.5 - u) ** 2, -(1.5 - u), 1])]
    else:
        a = np.abs(u)
        sg = np.sign(u)
        inner = [2 / 3 - a * a + 0.5 * a ** 3, sg * (-2 * a + 1.5 * a * a), -2 + 3 * a]
        outer = [(2 - a) ** 3 / 6, -sg * 0.5 * (2 - a) ** 2, 2 - a]
        pieces = [((-2, -1), outer), ((-1, 1), inner), ((1, 2), outer)]
    out = np.zeros_like(u)
    for (lo, hi), vals in pieces:
        m = (u >= lo) & (u < hi)
        out = np.where(m, vals[deriv], out)
    return out


def basis(geo, X, a, deriv=0):
    """(n, nnodes[a]) matrix of ψ_i^(deriv)(X_k) along direction a (in grid units⁻ᵈᵉʳⁱᵛ)."""
    s = geo.s(X, a)
    nn = geo.nnodes[a]
    top = nn - 1
    M = np.zeros((len(s), nn))
    for g in range(-4, nn + 4):
        b = bspline(s - g, geo.order, deriv) * geo.inv_h[a] ** deriv
        if geo.periodic[a]:
            i = g % nn
        else:
            i = -g if g < 0 else (2 * top - g if g > top else g)
            if not 0 <= i <= top:
                assert not b.any()
                continue
        M[:, i] += b
    return M


def ref_eval(geo, X, F, derivs):
    """Σ_i F_i Π_a ψ^(derivs[a])(X_k, a), F global (z, y, x)."""
    d = geo.d
    letters = "xyz"[:d]
    mats = [basis(geo, X, a, derivs[a]) for a in range(d)]
    spec = ",".join("k" + letters[a] for a in range(d)) + "," + letters[::-1] + "->k"
    return np.einsum(spec, *mats, F.reshape(tuple(reversed(geo.nnodes))))


def ref_deposit(geo, X, q):
    d = geo.d
    letters = "xyz"[:d]
    mats = [basis(geo, X, a) for a in range(d)]
    spec = "k," + ",".join("k" + letters[a] for a in range(d)) + "->" + letters[::-1]
    return np.einsum(spec, q, *mats).reshape(geo.gshape)


# -- particles -----------------------------------------------------------------------------
def below(lo, hi):
    """The periodic upper boundary from below, far enough that (x − lo)/Δ < cells."""
    return lo + (hi - lo) * (1 - 1e-14)


def particles(geo, rng, n=150):
    """Uniform particles plus, per direction, ones within a cell of each wall, exactly on the
    walls (and one ulp above the upper wall: on it up to rounding), at periodic boundaries."""
    d = geo.d
    lo, hi, h = geo.lo, geo.hi, geo.h
    rows = [lo + rng.random((n, d)) * (hi - lo)]
    for a in range(d):
        if geo.periodic[a]:
            # (one ulp below hi can round to s = nnodes: see test_periodic_upper_rounding)
            special = [lo[a], below(lo[a], hi[a]), lo[a] + 1e-15, hi[a] - 1e-13]
        else:
            special = list(lo[a] + rng.random(6) * h[a]) + list(hi[a] - rng.random(6) * h[a])
            special += [lo[a], hi[a], np.nextafter(hi[a], np.inf), lo[a] + 1e-14 * h[a]]
        for v in special:
            x = lo + rng.random(d) * (hi - lo)
            x[a] = v
            rows.append(x[None])
    # corners: every direction on a boundary at once
    for combo in itertools.product((0, 1), repeat=d):
        x = np.where(np.array(combo) == 0, lo,
                     np.where(geo.periodic == 1, below(lo, hi), hi))
        rows.append(x[None])
    return np.concatenate(rows)


def random_field(geo, rng):
    return rng.normal(size=tuple(reversed(geo.nnodes)))


def scale_close(a, b, tol):
    """|a − b| ≤ tol · max|b| (relative to the size of the result, robust to cancellations)."""
    a, b = np.asarray(a), np.asarray(b)
    scale = max(np.abs(b).max(), 1e-300)
    err = np.abs(a - b).max()
    assert err <= tol * scale, f"max error {err:.3e} > {tol:.0e} × {scale:.3e}"


def readonly(a):
    a.setflags(write=False)
    return a


def run_all(ks, geo, X, q, F, theta):
    """Every kernel of the set; each must return −1."""
    n, d = X.shape
    loc = geo.local(F)
    out = np.zeros(geo.size())
    A = np.zeros((n, d))
    val = np.zeros(n)
    grad = np.zeros((n, d))
    d2 = np.zeros(n)
    assert ks.deposit(X, q, *geo.args, out) == -1
    assert ks.accelerations(X, loc, theta, G, *geo.args, A) == -1
    assert ks.interpolate(X, loc, *geo.args, val) == -1
    assert ks.gradient(X, loc, *geo.args, grad) == -1
    assert ks.second_z(X, loc, *geo.args, d2) == -1
    return dict(deposit=out, accelerations=A, interpolate=val, gradient=grad, second_z=d2)


# -- selection -----------------------------------------------------------------------------
def test_selection():
    assert kernel_set(1, 3).deposit is cubic1d.deposit
    assert kernel_set(1, 3).accelerations is cubic1d.accelerations
    assert kernel_set(1, 3).accelerations_value is cubic1d.accelerations_value
    assert kernel_set(1, 3).deposit_heated is not GENERIC.deposit_heated  # composed on cubic1d
    assert kernel_set(1, 3).interpolate is cubic1d.interpolate
    assert kernel_set(2, 3).deposit is cubic2d.deposit
    assert kernel_set(2, 3).accelerations is cubic2d.accelerations
    assert kernel_set(2, 3).interpolate is cubic2d.interpolate
    assert kernel_set(3, 3).deposit is cubic3d.deposit
    assert kernel_set(3, 3).accelerations is cubic3d.accelerations
    assert kernel_set(3, 3).interpolate is cubic3d.interpolate
    for d, order in itertools.product((1, 2, 3), (1, 2, 3)):
        ks = kernel_set(d, order)
        assert isinstance(ks, KernelSet)
        assert ks.gradient is particle_mesh.gather_gradient
        assert ks.second_z is particle_mesh.second_z
        if (d, order) not in ((1, 3), (2, 3), (3, 3)):
            assert ks is GENERIC
        assert generic_kernel_set(d, order) is GENERIC
    for bad in ((0, 3), (4, 3), (2, 0), (2, 4)):
        with pytest.raises(ValueError):
            kernel_set(*bad)


# -- agreement -----------------------------------------------------------------------------
@pytest.mark.parametrize("d,order,cells,per", CASES, ids=CASE_IDS)
def test_set_agrees_with_generic_and_reference(d, order, cells, per):
    geo = Geo(cells, per, order)
    rng = np.random.default_rng(10 * d + order)
    X = particles(geo, rng)
    n = len(X)
    q = rng.uniform(0.5, 2.0, n)
    theta = rng.uniform(0.5, 2.0, n)
    F = random_field(geo, rng)
    fast = run_all(kernel_set(d, order), geo, X, q, F, theta)
    gen = run_all(GENERIC, geo, X, q, F, theta)
    for key in fast:
        scale_close(fast[key], gen[key], 1e-13)
    # generic kernels against the dense reference
    scale_close(geo.to_global(gen["deposit"]), ref_deposit(geo, X, q), 1e-12)
    scale_close(gen["interpolate"], ref_eval(geo, X, F, [0] * d), 1e-12)
    for a in range(d):
        derivs = [0] * d
        derivs[a] = 1
        scale_close(gen["gradient"][:, a], ref_eval(geo, X, F, derivs), 1e-12)
    derivs = [0] * d
    derivs[-1] = 2
    z2 = ref_eval(geo, X, F, derivs)
    if order == 1:
        assert not z2.any() and not gen["second_z"].any()
    else:
        scale_close(gen["second_z"], z2, 1e-12)
    # accelerations = −θ ∇ − g e_z, for the fast set and the generic one
    for res in (fast, gen):
        expect = -theta[:, None] * res["gradient"]
        expect[:, -1] -= G
        scale_close(res["accelerations"], expect, 1e-13)


@pytest.mark.parametrize("d,order,cells,per", CASES, ids=CASE_IDS)
def test_deposit_conserves_charge(d, order, cells, per):
    geo = Geo(cells, per, order)
    rng = np.random.default_rng(20 + d + order)
    X = particles(geo, rng, n=400)
    q = rng.uniform(0.5, 2.0, len(X))
    for ks in (kernel_set(d, order), GENERIC):
        out = np.zeros(geo.size())
        assert ks.deposit(X, q, *geo.args, out) == -1
        assert out.sum() == pytest.approx(q.sum(), rel=1e-13)            # ghosted array
        assert geo.to_global(out).sum() == pytest.approx(q.sum(), rel=1e-13)  # ghosts summed
        assert out.min() >= 0.0


# -- second_z ------------------------------------------------------------------------------
@pytest.mark.parametrize("d,order,cells,per", CASES, ids=CASE_IDS)
def test_second_z_is_finite_difference_of_interpolant(d, order, cells, per):
    geo = Geo(cells, per, order)
    rng = np.random.default_rng(30 + d + order)
    F = random_field(geo, rng)
    loc = geo.local(F)
    ks = kernel_set(d, order)
    z = d - 1
    X = geo.lo + rng.random((300, d)) * (geo.hi - geo.lo)
    # away from walls (periodic Z: anywhere)
    X[:, z] = geo.lo[z] + geo.h[z] * rng.uniform(1.0, geo.cells[z] - 1.0, len(X))
    eps = 1e-3 * geo.h[z]
    s = geo.s(X, z)
    knots = s - np.floor(s) if order != 2 else s + 0.5 - np.floor(s + 0.5)
    keep = (knots > 2e-3) & (knots < 1 - 2e-3)  # no spline knot within ε
    X = X[keep]
    v = {}
    for sign in (-1, 0, 1):
        Xs = X.copy()
        Xs[:, z] += sign * eps
        v[sign] = np.zeros(len(X))
        assert ks.interpolate(Xs, loc, *geo.args, v[sign]) == -1
    fd = (v[1] - 2 * v[0] + v[-1]) / eps ** 2
    d2 = np.zeros(len(X))
    assert ks.second_z(X, loc, *geo.args, d2) == -1
    if order == 1:
        assert not d2.any()
        # piecewise linear in Z: the difference quotient is rounding only
        assert np.abs(fd).max() <= 1e-6 * np.abs(F).max() * geo.inv_h[z] ** 2
    else:
        scale_close(d2, fd, 1e-6)


@pytest.mark.parametrize("d,order,cells,per", WALL_Z, ids=WALL_Z_IDS)
def test_second_z_of_reproduced_quadratic(d, order, cells, per):
    """Σ_i z_i² ψ_i(z) = z² + c Δ² (c = 1/3 cubic, 1/4 quadratic: the spline's variance), so
    ∂_Z = 2z and ∂²_Z = 2.  With walls, the folded spline reproduces (z − wall)² (even about
    the wall) as long as the other wall's fold is not reached: test each wall's half."""
    geo = Geo(cells, per, order)
    rng = np.random.default_rng(40 + d + order)
    ks = kernel_set(d, order)
    z = d - 1
    top = geo.cells[z]
    reach = (order + 1) / 2  # half-width of the spline's support, in cells
    zn = geo.coords(z)
    for wall, (smin, smax) in ((geo.lo[z], (0.0, top - reach)), (geo.hi[z], (reach, top))):
        prof = (zn - wall) ** 2
        F = np.broadcast_to(prof.reshape((-1,) + (1,) * (d - 1)),
                            tuple(reversed(geo.nnodes))).copy()
        loc = geo.local(F)
        X = geo.lo + rng.random((200, d)) * (geo.hi - geo.lo)
        X[:, z] = geo.lo[z] + geo.h[z] * rng.uniform(smin, smax, len(X))
        X[:3, z] = [geo.lo[z] + smin * geo.h[z], geo.lo[z] + smax * geo.h[z], wall]
        n = len(X)
        d2 = np.zeros(n)
        val = np.zeros(n)
        grad = np.zeros((n, d))
        assert ks.second_z(X, loc, *geo.args, d2) == -1
        assert ks.interpolate(X, loc, *geo.args, val) == -1
        assert ks.gradient(X, loc, *geo.args, grad) == -1
        zz = X[:, z] - wall
        if order == 1:
            assert not d2.any()
            t = geo.s(X, z) - np.floor(geo.s(X, z))
            np.testing.assert_allclose(val, zz ** 2 + t * (1 - t) * geo.h[z] ** 2,
                                       rtol=1e-12, atol=1e-14)
        else:
            c = 1 / 3 if order == 3 else 1 / 4
            np.testing.assert_allclose(d2, 2.0, rtol=1e-9)
            np.testing.assert_allclose(val, zz ** 2 + c * geo.h[z] ** 2, rtol=1e-12)
            scale_close(grad[:, z], 2 * zz, 1e-12)
            if d > 1:
                assert np.abs(grad[:, :z]).max() < 1e-12


# -- bad particles -------------------------------------------------------------------------
def check_reports(ks, geo, X, bad, q, F, theta):
    """Kernels called on X (whose first bad particle is `bad`) return `bad`, leave that
    particle's (and later particles') output untouched, and deposit exactly what the good
    prefix deposits."""
    n, d = X.shape
    loc = geo.local(F)
    out = np.zeros(geo.size())
    assert ks.deposit(X, q, *geo.args, out) == bad
    ref = np.zeros(geo.size())
    assert ks.deposit(X[:bad], q[:bad], *geo.args, ref) == -1
    assert np.array_equal(out, ref)
    sentinel = 12345.0
    A = np.full((n, d), sentinel)
    assert ks.accelerations(X, loc, theta, G, *geo.args, A) == bad
    assert (A[bad:] == sentinel).all() and (A[:bad] != sentinel).all()
    for kern, shape in ((ks.interpolate, (n,)), (ks.gradient, (n, d)), (ks.second_z, (n,))):
        res = np.full(shape, sentinel)
        assert kern(X, loc, *geo.args, res) == bad
        assert (res[bad:] == sentinel).all() and (res[:bad] != sentinel).all()


@pytest.mark.parametrize("d,order,cells,per", CASES, ids=CASE_IDS)
def test_off_grid_and_nonfinite_reported_not_written(d, order, cells, per):
    geo = Geo(cells, per, order)
    rng = np.random.default_rng(50 + d + order)
    F = random_field(geo, rng)
    base = particles(geo, rng, n=30)
    q = rng.uniform(0.5, 2.0, len(base) + 1)
    theta = rng.uniform(0.5, 2.0, len(base) + 1)
    bads = []
    for a in range(d):
        for v in (np.nan, np.inf, -np.inf):
            bads.append((a, v))
        if geo.periodic[a]:
            bads.append((a, geo.hi[a] + 2.5 * geo.h[a]))  # beyond the ghost layer
            bads.append((a, geo.lo[a] - 2.5 * geo.h[a]))
        else:
            bads.append((a, geo.lo[a] - 1e-9 * geo.h[a]))  # just below the wall
            bads.append((a, geo.hi[a] + 1e-6 * geo.h[a]))  # above, beyond rounding
            bads.append((a, geo.hi[a] + 0.5 * geo.h[a]))
    for ks in (kernel_set(d, order), GENERIC):
        for a, v in bads:
            j = int(rng.integers(1, len(base)))
            x = geo.lo + 0.5 * (geo.hi - geo.lo)
            x[a] = v
            X = np.concatenate([base[:j], x[None], base[j:]])
            check_reports(ks, geo, X, j, q, F, theta)


SUBDOMAINS = {
    # (cells, periodic, owned node ranges per direction)
    1: [([16], [1], [(0, 6)]), ([16], [0], [(5, 10)])],
    2: [([16, 14], [1, 0], [(5, 10), (4, 8)]), ([16, 14], [1, 0], [(0, 6), (0, 7)]),
        ([15, 16], [0, 1], [(4, 8), (10, 16)])],
    3: [([14, 12, 13], [1, 1, 0], [(4, 9), (0, 5), (4, 9)]),
        ([13, 14, 14], [0, 1, 0], [(4, 8), (9, 14), (6, 11)])],
}
SUB_CASES = [(d, order, *c) for d in (1, 2, 3) for order in (1, 2, 3) for c in SUBDOMAINS[d]]


@pytest.mark.parametrize("d,order,cells,per,owned", SUB_CASES)
def test_subdomain(d, order, cells, per, owned):
    """A rank's ghosted window (gs > 0, or gs < 0 at a periodic edge): particles in its cells
    match the reference; one a cell beyond the ghost layer is reported, nothing written."""
    geo = Geo(cells, per, order, owned=owned)
    full = np.where(geo.periodic, geo.nnodes + 2 * WIDTH, geo.nnodes)
    assert (geo.gm[:geo.d] < full).any()  # a strict sub-window
    rng = np.random.default_rng(60 + d + order)
    F = random_field(geo, rng)
    n = 120
    lo_c = np.array([s for s, e in owned], float)
    hi_c = np.array([min(e, c) for (s, e), c in zip(owned, geo.cells)], float)
    S = lo_c + rng.random((n, d)) * (hi_c - lo_c)
    S[0] = lo_c
    S[1] = hi_c * (1 - 1e-14)
    X = geo.lo + S * geo.h
    q = rng.uniform(0.5, 2.0, n + 1)
    theta = rng.uniform(0.5, 2.0, n + 1)
    fast = run_all(kernel_set(d, order), geo, X, q[:n], F, theta[:n])
    gen = run_all(GENERIC, geo, X, q[:n], F, theta[:n])
    for key in fast:
        scale_close(fast[key], gen[key], 1e-13)
    scale_close(gen["interpolate"], ref_eval(geo, X, F, [0] * d), 1e-12)
    scale_close(geo.to_global(gen["deposit"]), ref_deposit(geo, X, q[:n]), 1e-12)
    for a in range(d):
        # a cell 2 beyond the owned ones / 3 before: some stencil node is outside the window
        # for every order (or the cell is outside the walls; reported too)
        for cell in (hi_c[a] + 2, lo_c[a] - 3):
            for ks in (kernel_set(d, order), GENERIC):
                j = int(rng.integers(1, n))
                x = geo.lo + (lo_c + 0.5 * (hi_c - lo_c)) * geo.h
                x[a] = geo.lo[a] + (cell + rng.uniform(0.1, 0.9)) * geo.h[a]
                Xb = np.concatenate([X[:j], x[None], X[j:]])
                check_reports(ks, geo, Xb, j, q, F, theta)


def test_periodic_upper_rounding():
    """x one ulp below a periodic upper boundary can give (x − lo)/Δ == cells after rounding
    (here lo = −0.3, 12 cells on 2π): the kernels wrap it to s = 0 (the same point of the
    torus) instead of reaching past the ghost layer — same values as the particle at lo."""
    geo = Geo([12, 9], [1, 0], 3)
    x = np.nextafter(geo.hi[0], -np.inf)
    assert (x - geo.lo[0]) * geo.inv_h[0] == 12.0
    X = np.array([[1.0, 1.0], [x, 1.0]])
    X_lo = np.array([[1.0, 1.0], [geo.lo[0], 1.0]])
    rng = np.random.default_rng(7)
    F = random_field(geo, rng)
    for ks in (kernel_set(2, 3), GENERIC):
        got = run_all(ks, geo, X, np.ones(2), F, np.ones(2))
        ref = run_all(ks, geo, X_lo, np.ones(2), F, np.ones(2))
        for key in got:
            scale_close(got[key], ref[key], 1e-13)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_fast_kernels_refuse_a_grid_array_smaller_than_the_local_grid(d):
    """The unrolled kernels index without wraparound checks inside ranges proven against gm;
    an array shorter than the local grid is refused before any particle is touched."""
    cells, per = CONFIGS[d][0]
    geo = Geo(cells, per, 3)
    rng = np.random.default_rng(5)
    X = geo.lo + rng.uniform(0.3, 0.7, (50, d)) * (geo.hi - geo.lo)
    args = (geo.lo, geo.inv_h, 3, geo.nnodes, geo.periodic, geo.gs, geo.gm)
    short = np.zeros(int(np.prod(geo.gm)) - 1)
    ks = kernel_set(d, 3)
    with pytest.raises(ValueError, match="smaller than the local grid"):
        ks.deposit(X, np.ones(50), *args, short)
    with pytest.raises(ValueError, match="smaller than the local grid"):
        ks.interpolate(X, readonly(short.copy()), *args, np.zeros(50))
    with pytest.raises(ValueError, match="smaller than the local grid"):
        ks.accelerations(X, readonly(short.copy()), np.ones(50), G, *args, np.zeros((50, d)))
    assert not short.any()


@pytest.mark.parametrize("sort", [False, True])
@pytest.mark.parametrize("vdim,vmap", [(2, [0, 1]), (3, [0, 2])])
def test_cell_runs_gather_equals_the_per_particle_gather(sort, vdim, vmap):
    """cubic2d.accelerations_runs (the kernel set's gather: a cell's 16 field values loaded
    once for the consecutive particles in that cell, vectorised) gives the per-particle
    accelerations_value's A, values and kick to an ulp, walls included (those particles take
    the checked path), on particles in any order and sorted by cell."""
    cells, per = [12, 9], [1, 0]
    geo = Geo(cells, per, 3)
    rng = np.random.default_rng(17)
    n = 3000
    X = geo.lo + rng.uniform(0.0, 1.0, (n, 2)) * (geo.hi - geo.lo)
    X[:200, 1] = geo.lo[1] + rng.uniform(0.0, 1.5, 200) * geo.h[1]   # folded at the floor
    X[200:400, 1] = geo.hi[1] - rng.uniform(0.0, 1.5, 200) * geo.h[1]  # and the lid
    if sort:
        order = np.empty(n, dtype=np.int64)
        assert particle_mesh.cell_order(X, geo.lo, geo.inv_h, geo.cells, order)
        X = X[order].copy()
        key = [tuple(np.floor((x - geo.lo) / geo.h).astype(int))[::-1] for x in X]
        assert all(a <= b for a, b in zip(key, key[1:]))  # row-major, last direction slowest
    loc = readonly(rng.normal(size=int(np.prod(geo.gm))))
    theta = rng.uniform(1.0, 2.0, n)
    vmap = np.array(vmap, dtype=np.int64)
    V = rng.normal(size=(n, vdim))
    args = (geo.lo, geo.inv_h, 3, geo.nnodes, geo.periodic, geo.gs, geo.gm)
    A1, A2, v1, v2, V1, V2 = (np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n), np.zeros(n),
                              V.copy(), V.copy())
    assert cubic2d.accelerations_runs(X, loc, theta, G, *args, A1, v1, V1, 0.05, vmap) == -1
    assert cubic2d.accelerations_value(X, loc, theta, G, *args, A2, v2, V2, 0.05, vmap) == -1
    assert np.abs(A1 - A2).max() <= 2e-15 * np.abs(A2).max()  # FMA contraction: an ulp
    assert np.abs(v1 - v2).max() <= 2e-15 * np.abs(v2).max()
    assert np.abs(V1 - V2).max() <= 2e-15 * np.abs(V2).max()
    assert kernel_set(2, 3).accelerations_value is cubic2d.gather
    A3 = np.zeros((n, 2))  # no values, no kick
    assert cubic2d.gather(X, loc, theta, G, *args, A3, np.zeros(0), np.zeros((0, 1)), 0.0,
                          np.zeros(0, dtype=np.int64)) == -1
    assert np.array_equal(A3, A1)
    # an off-grid particle is reported, as by the per-particle kernel
    X[1500] = geo.hi + 1.0
    assert cubic2d.accelerations_runs(X, loc, theta, G, *args, A1, v1, V1, 0.05, vmap) == 1500


@pytest.mark.parametrize("heat", [False, True])
def test_cell_runs_deposit_equals_the_per_particle_deposit(heat):
    """cubic2d.deposit_runs (the kernel set's deposit_heated on the swarm's arrays: a cell's
    particles summed in one vectorised loop, the cell's 16 nodes written once) against the
    per-particle deposit_heated: the same θ update bit for bit, the deposit to round-off (the
    sums reordered), walls included, particles sorted by cell; a P ≤ 0 is reported at its
    particle with nothing written for it."""
    cells, per = [12, 9], [1, 0]
    geo = Geo(cells, per, 3)
    rng = np.random.default_rng(29)
    n = 3000
    X = geo.lo + rng.uniform(0.0, 1.0, (n, 2)) * (geo.hi - geo.lo)
    X[:200, 1] = geo.lo[1] + rng.uniform(0.0, 1.5, 200) * geo.h[1]
    order = np.empty(n, dtype=np.int64)
    particle_mesh.cell_order(X, geo.lo, geo.inv_h, geo.cells, order)
    X = X[order].copy()
    m, th = rng.uniform(0.5, 1.5, n), rng.uniform(1.0, 2.0, n)
    now, prev = rng.uniform(1.0, 1.5, n), rng.uniform(1.0, 1.5, n)
    G = rng.uniform(0.0, 1.0, 2 * n) if heat else np.zeros(0)
    e = np.zeros(0)
    now_, prev_ = (now, prev) if heat else (e, e)
    args = (geo.lo, geo.inv_h, 3, geo.nnodes, geo.periodic, geo.gs, geo.gm)
    size = int(np.prod(geo.gm))
    outs, thetas, prevs = [], [], []
    for kernel in (cubic2d.deposit_runs, cubic2d.deposit_heated):
        t, p, out = th.copy(), prev_.copy(), np.zeros(size)
        assert kernel(X, m, t, 0.37, G, now_, p, 0.2, *args, out, np.zeros(n)) == -1
        outs.append(out), thetas.append(t), prevs.append(p)
    assert np.array_equal(thetas[0], thetas[1]) and np.array_equal(prevs[0], prevs[1])
    assert np.abs(outs[0] - outs[1]).max() <= 1e-13 * np.abs(outs[1]).max()
    assert kernel_set(2, 3).deposit_heated is cubic2d.deposit_mass_theta
    if heat:  # a P ≤ 0 in the middle of a run
        now2 = now.copy()
        k = int(np.argmax(np.diff(np.floor((X[:, 0] - geo.lo[0]) * geo.inv_h[0])) == 0)) + 1
        now2[k] = -1.0
        t, p = th.copy(), prev.copy()
        assert cubic2d.deposit_runs(X, m, t, 0.37, G, now2, p, 0.2, *args, np.zeros(size),
                                    np.zeros(n)) == k
        assert t[k] == th[k] and p[k] == prev[k]


def test_cell_runs_partition_the_particles_by_cell():
    """cubic2d.cell_runs: the runs cover 0 … n in order, a fast run is a maximal stretch of
    particles in one cell whose key is that cell's first stencil node (in the local array,
    every node of the stencil inside it), and every other particle (near a wall, off the
    local array, not finite) is a run of its own with a negative key."""
    geo = Geo([12, 9], [1, 0], 3, owned=[(0, 12), (2, 6)])
    rng = np.random.default_rng(41)
    n = 2000
    X = geo.lo + rng.uniform(0.0, 1.0, (n, 2)) * (geo.hi - geo.lo)
    X[5] = [np.nan, 1.0]
    X[6] = [np.inf, 1.0]
    order = np.empty(n, dtype=np.int64)
    particle_mesh.cell_order(X, geo.lo, geo.inv_h, geo.cells, order)
    X = X[order].copy()
    key, starts = np.empty(n, dtype=np.int32), np.empty(n + 1, dtype=np.int64)
    m = cubic2d.cell_runs(X, *geo.args, key, starts)
    assert starts[0] == 0 and starts[m] == n and np.all(np.diff(starts[:m + 1]) > 0)
    s = np.stack([(X[:, a] - geo.lo[a]) * geo.inv_h[a] for a in range(2)], axis=1)
    first = np.floor(s) - 1 - geo.gs[:2]  # local index of each direction's first node
    with np.errstate(invalid="ignore"):
        fast = np.all((first >= 0) & (first <= geo.gm[:2] - 4), axis=1)
        fast &= (np.floor(s[:, 1]) >= 1) & (np.floor(s[:, 1]) <= geo.nnodes[1] - 3)  # walls
    assert fast.sum() > n // 4 and (~fast).sum() > n // 4
    runs = [(starts[i], starts[i + 1]) for i in range(m)]
    for k, e in runs:
        if fast[k]:
            cell = first[k, 1] * geo.gm[0] + first[k, 0]
            assert np.all(key[k:e] == cell) and np.all(fast[k:e])
            assert e == n or not fast[e] or key[e] != cell  # maximal
        else:  # a run of its own: a negative key that differs from its neighbours'
            assert e == k + 1 and key[k] < 0
            assert (k == 0 or key[k - 1] != key[k]) and (e == n or key[e] != key[k])
    assert sum(e - k for k, e in runs if fast[k]) == fast.sum()


def test_runs_that_do_not_describe_the_particles_are_refused():
    """The run kernels index the grid from the runs' keys: runs out of order or past the
    particles, or a key past the local grid, raise before anything is written outside."""
    geo = Geo([12, 9], [1, 0], 3)
    rng = np.random.default_rng(43)
    n = 300
    X = geo.lo + rng.uniform(0.2, 0.8, (n, 2)) * (geo.hi - geo.lo)
    key, starts = np.empty(n, dtype=np.int32), np.empty(n + 1, dtype=np.int64)
    m = cubic2d.cell_runs(X, *geo.args, key, starts)
    m_, th, A, V = np.ones(n), np.ones(n), np.zeros((n, 2)), np.zeros((n, 2))
    e, vm = np.zeros(0), np.array([0, 1])
    F = readonly(rng.normal(size=geo.size()))
    good = np.zeros(geo.size())
    assert cubic2d.deposit_cells(X, m_, th, 1.0, e, e, e, 0.0, *geo.args, good, e, key, starts,
                                 m) == -1
    assert np.isclose(good.sum(), n)
    bad_key = key.copy()
    bad_key[starts[1]] = geo.size()  # past the grid
    bad_starts = starts.copy()
    bad_starts[m] = n + 5            # past the particles
    for k_, s_ in ((bad_key, starts), (key, bad_starts)):
        out = np.zeros(geo.size() + 64)
        with pytest.raises(ValueError, match="cell runs do not describe"):
            cubic2d.deposit_cells(X, m_, th, 1.0, e, e, e, 0.0, *geo.args, out, e, k_, s_, m)
        assert not out[geo.size():].any()
        with pytest.raises(ValueError, match="cell runs do not describe"):
            cubic2d.gather_cells(X, F, th, G, *geo.args, A, np.zeros(n), V, 0.1, vm,
                                 V.reshape(-1), k_, s_, m)


def test_the_gather_reuses_the_deposits_runs_only_for_the_same_particles():
    """A CellRuns computed by the deposit serves the gather of the same array; for another
    array (or after `forget`) the gather finds its own runs: the result is the same either
    way, and equals the per-particle gather's."""
    geo = Geo([12, 9], [1, 0], 3)
    rng = np.random.default_rng(47)
    n = 1000
    X = geo.lo + rng.uniform(0.0, 1.0, (n, 2)) * (geo.hi - geo.lo)
    order = np.empty(n, dtype=np.int64)
    particle_mesh.cell_order(X, geo.lo, geo.inv_h, geo.cells, order)
    X = X[order].copy()
    F, th = readonly(rng.normal(size=geo.size())), rng.uniform(1.0, 2.0, n)
    e, vm = np.zeros(0), np.array([0, 1])
    runs = cubic2d.CellRuns()
    assert cubic2d.deposit_mass_theta(X, np.ones(n), th, 1.0, e, e, e, 0.0, *geo.args,
                                      np.zeros(geo.size()), e, runs=runs) == -1
    assert runs.describe(X, geo.gm) and not runs.describe(X.copy(), geo.gm)
    ref = np.zeros((n, 2))
    assert cubic2d.accelerations_value(X, F, th, G, *geo.args, ref, e, np.zeros((0, 1)), 0.0,
                                       np.zeros(0, dtype=np.int64)) == -1
    Y = X[::-1].copy()  # other particles: the runs do not describe them
    refY = np.zeros((n, 2))
    cubic2d.accelerations_value(Y, F, th[::-1].copy(), G, *geo.args, refY, e,
                                np.zeros((0, 1)), 0.0, np.zeros(0, dtype=np.int64))
    for arr, t, want in ((X, th, ref), (Y, th[::-1].copy(), refY)):
        A = np.zeros((n, 2))
        assert cubic2d.gather(arr, F, t, G, *geo.args, A, e, np.zeros((0, 1)), 0.0,
                              np.zeros(0, dtype=np.int64), runs=runs) == -1
        assert np.abs(A - want).max() <= 2e-15 * np.abs(want).max()
    runs.forget()
    assert not runs.describe(X, geo.gm)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_outside_indices_lists_exactly_the_particles_owned_elsewhere(d):
    """particle_mesh.outside_indices (the migration's test) against owner_cells: the
    particles whose cell lies outside this rank's range, in order, NaN and the periodic wrap
    and the top wall included."""
    rng = np.random.default_rng(53 + d)
    cells = np.array([8, 6, 10][:d])
    per = np.array([1, 0, 0][:d])
    lo, inv_h = np.zeros(d), np.full(d, 2.0)
    first = np.array([2, 0, 3][:d], dtype=np.int64)  # as Grid.cell_first
    last = np.array([6, 6, 10][:d], dtype=np.int64)
    n = 3000
    X = rng.uniform(0.0, 1.0, (n, d)) * cells / inv_h
    X[10, 0] = np.nan
    X[11, -1] = cells[-1] / inv_h[-1]  # on the top wall: the last cell
    X[12, 0] = -1e-17                   # wraps to the last cell
    idx = np.zeros(n, dtype=np.int64)
    c = particle_mesh.outside_indices(X, lo, inv_h, cells, per, first, last, idx)
    fine = np.isfinite(X).all(axis=1)
    cell = np.zeros((n, d), dtype=np.int64)
    cf = np.zeros((fine.sum(), d), dtype=np.int64)
    assert particle_mesh.owner_cells(np.ascontiguousarray(X[fine]), lo, inv_h, cells, per,
                                     cf) == -1
    cell[fine] = cf
    inside = fine & np.all((cell >= first) & (cell < last), axis=1)
    assert c == (~inside).sum() and 0 < c < n
    assert np.array_equal(idx[:c], np.flatnonzero(~inside))
    Xin = np.ascontiguousarray(X[inside])
    assert particle_mesh.outside_indices(Xin, lo, inv_h, cells, per, first, last, idx) == 0


@pytest.mark.parametrize("sort", [False, True])
def test_cell_runs_gather_3d_equals_the_per_particle_gather(sort):
    """cubic3d.gather (the 3D kernel set's gather: a cell's 64 field values loaded once for
    the consecutive particles in that cell, vectorised) gives the per-particle
    accelerations_value's A, values and kick to an ulp, walls included (those particles take
    the checked path), in any order and sorted by cell; runs of other particles are not
    reused, and an off-grid particle is reported."""
    geo = Geo([6, 5, 7], [1, 1, 0], 3)
    rng = np.random.default_rng(59)
    n = 3000
    X = geo.lo + rng.uniform(0.0, 1.0, (n, 3)) * (geo.hi - geo.lo)
    X[:200, 2] = geo.lo[2] + rng.uniform(0.0, 1.5, 200) * geo.h[2]    # near the floor
    X[200:400, 2] = geo.hi[2] - rng.uniform(0.0, 1.5, 200) * geo.h[2]  # and the lid
    if sort:
        order = np.empty(n, dtype=np.int64)
        assert particle_mesh.cell_order(X, geo.lo, geo.inv_h, geo.cells, order)
        X = X[order].copy()
    loc = readonly(rng.normal(size=int(np.prod(geo.gm))))
    theta = rng.uniform(1.0, 2.0, n)
    vmap = np.array([0, 1, 2], dtype=np.int64)
    V = rng.normal(size=(n, 3))
    args = (geo.lo, geo.inv_h, 3, geo.nnodes, geo.periodic, geo.gs, geo.gm)
    A1, A2, v1, v2, V1, V2 = (np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n), np.zeros(n),
                              V.copy(), V.copy())
    runs = cubic3d.CellRuns3()
    assert cubic3d.gather(X, loc, theta, G, *args, A1, v1, V1, 0.05, vmap, runs=runs) == -1
    assert cubic3d.accelerations_value(X, loc, theta, G, *args, A2, v2, V2, 0.05, vmap) == -1
    assert runs.describe(X, geo.gm) and (runs.m < n // 2 if sort else runs.m > 0.9 * n)
    assert np.abs(A1 - A2).max() <= 2e-15 * np.abs(A2).max()
    assert np.abs(v1 - v2).max() <= 2e-15 * np.abs(v2).max()
    assert np.abs(V1 - V2).max() <= 2e-15 * np.abs(V2).max()
    assert kernel_set(3, 3).accelerations_value is cubic3d.gather
    Y = X[::-1].copy()  # other particles: the runs are found again
    A3, A4 = np.zeros((n, 3)), np.zeros((n, 3))
    e, e1 = np.zeros(0), np.zeros((0, 1))
    assert cubic3d.gather(Y, loc, theta[::-1].copy(), G, *args, A3, e, e1, 0.0, vmap[:0],
                          runs=runs) == -1
    cubic3d.accelerations_value(Y, loc, theta[::-1].copy(), G, *args, A4, e, e1, 0.0, vmap[:0])
    assert np.abs(A3 - A4).max() <= 2e-15 * np.abs(A4).max()
    X[1500] = geo.hi + 1.0
    assert cubic3d.gather(X, loc, theta, G, *args, A1, v1, V1, 0.05, vmap) == 1500
