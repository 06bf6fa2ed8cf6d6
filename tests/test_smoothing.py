"""HelmholtzSmoother: µ̃ = (1 − α²∇²)⁻¹ µ with M = Γ(I − α²L): geometric MG and the exact
solvers (fft: FFT + Thomas, cholesky).

Runs serially and under mpiexec -n 2 / -n 3 (all tests are in-process on PETSc.COMM_WORLD)."""
import numpy as np
import pytest

from conftest import PETSc, parallel_only
from hpm_petsc.grid import Grid
from hpm_petsc.smoothing import HelmholtzSmoother, resolve_solver

TWO_PI = 2.0 * np.pi


def make_grid(cells, periodic, upper=None, comm=None):
    upper = upper if upper is not None else [TWO_PI] * len(cells)
    return Grid(comm or PETSc.COMM_WORLD, [0.0] * len(cells), upper, cells, periodic)


def fill(grid, fn):
    """Global Vec with fn(*coords) on the owned nodes (coords in x, (y,) z order)."""
    v = grid.global_vec()
    mesh = grid.owned_mesh()
    grid.owned(v)[...] = np.broadcast_to(fn(*mesh), grid.owned_shape)
    return v


def hash_field(grid, salt=0.0):
    """Deterministic pseudo-random field in [0.5, 1.5) from the global node indices."""
    def fn(*coords):
        idx = [np.rint((c - grid.lower[a]) / grid.h[a]) for a, c in enumerate(coords)]
        s = sum((12.9898 + 7.1 * a + salt) * i for a, i in enumerate(idx)) + 0.0 * sum(coords)
        return 0.5 + np.mod(np.sin(s) * 43758.5453, 1.0)
    return fill(grid, fn)


def wall_symbol(grid, ks):
    """Discrete Laplacian eigenvalue for mode numbers ks (per direction): periodic
    cos(k x) with integer k, wall direction cos(m π z / L) with m = ks[a]."""
    lam = 0.0
    for a, k in enumerate(ks):
        h, L = grid.h[a], grid.upper[a] - grid.lower[a]
        kk = k if grid.periodic[a] else k * np.pi / L
        lam += 4.0 / h ** 2 * np.sin(kk * h / 2.0) ** 2
    return lam


def mode(grid, ks):
    def fn(*coords):
        out = 1.0
        for a, (c, k) in enumerate(zip(coords, ks)):
            L = grid.upper[a] - grid.lower[a]
            kk = k if grid.periodic[a] else k * np.pi / L
            out = out * np.cos(kk * (c - grid.lower[a]))
        return out
    return fill(grid, fn)


def gamma_pair(sm, grid, u, w):
    """(<ΓAu, w>, <u, ΓAw>): equal when ΓA is symmetric."""
    au, aw = smooth(sm, grid, u), smooth(sm, grid, w)
    au.pointwiseMult(au, grid.gamma)
    aw.pointwiseMult(aw, grid.gamma)
    return au.dot(w), u.dot(aw)


def max_rel_err(grid, got, want):
    g, w = grid.owned(got), grid.owned(want)
    mpi = grid.comm.tompi4py()
    num = mpi.allreduce(float(np.max(np.abs(g - w), initial=0.0)), op=_max())
    den = mpi.allreduce(float(np.max(np.abs(w), initial=0.0)), op=_max())
    return num / den


def _max():
    from mpi4py import MPI
    return MPI.MAX


def smooth(sm, grid, src, guess=None):
    dst = grid.global_vec()
    if guess is None:
        dst.set(0.0)
    else:
        guess.copy(dst)
    sm.apply(src, dst)
    return dst


# -- 1. Fourier multiplier ------------------------------------------------------------
@pytest.mark.parametrize("cells,ks,levels", [
    ([32, 24], (3, 2), 3),
    ([32, 24], (0, 5), 3),
    ([48], (4,), 4),
    ([16, 12, 8], (2, 1, 3), 2),
])
def test_periodic_fourier_symbol(cells, ks, levels):
    grid = make_grid(cells, [1] * len(cells))
    alpha = 0.3927
    sm = HelmholtzSmoother(grid, alpha, levels=levels, rtol=1e-12)
    src = mode(grid, ks)
    out = smooth(sm, grid, src)
    want = src.duplicate()
    src.copy(want)
    want.scale(1.0 / (1.0 + alpha ** 2 * wall_symbol(grid, ks)))
    assert max_rel_err(grid, out, want) <= 1e-8
    sm.destroy()
    grid.destroy()


@pytest.mark.parametrize("dim", [1, 2])
def test_symbol_converges_second_order(dim):
    alpha, ks = 0.5, (3, 2)[:dim]
    errs = []
    for n in (16, 32, 64, 128):
        grid = make_grid([n] * dim, [1] * dim)
        sm = HelmholtzSmoother(grid, alpha, levels=3, rtol=1e-12)
        src = mode(grid, ks)
        out = smooth(sm, grid, src)
        want = src.duplicate()
        src.copy(want)
        want.scale(1.0 / (1.0 + alpha ** 2 * sum(k * k for k in ks)))  # continuum symbol
        errs.append(max_rel_err(grid, out, want))
        sm.destroy()
        grid.destroy()
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.1), (errs, orders)


# -- 2. walls --------------------------------------------------------------------------
@pytest.mark.parametrize("cells,periodic,upper,ks,levels", [
    ([32, 16], [1, 0], [TWO_PI, 3.0], (2, 3), 3),
    ([32, 16], [1, 0], [TWO_PI, 3.0], (0, 1), 5),
    ([16], [0], [2.5], (5,), 4),
    ([8, 8, 8], [1, 1, 0], [TWO_PI, TWO_PI, 2.0], (1, 2, 2), 2),
])
def test_wall_neumann_mode(cells, periodic, upper, ks, levels):
    grid = make_grid(cells, periodic, upper)
    alpha = 0.4
    sm = HelmholtzSmoother(grid, alpha, levels=levels, rtol=1e-12)
    src = mode(grid, ks)
    out = smooth(sm, grid, src)
    want = src.duplicate()
    src.copy(want)
    want.scale(1.0 / (1.0 + alpha ** 2 * wall_symbol(grid, ks)))
    assert max_rel_err(grid, out, want) <= 1e-8
    sm.destroy()
    grid.destroy()


@pytest.mark.parametrize("cells,periodic", [([32, 16], [1, 0]), ([16, 8], [0, 0]),
                                            ([8, 8, 8], [1, 0, 0])])
def test_gamma_weighted_sum_conserved(cells, periodic):
    grid = make_grid(cells, periodic)
    sm = HelmholtzSmoother(grid, 0.6, levels=2, rtol=1e-12)
    src = hash_field(grid)
    out = smooth(sm, grid, src)
    before, after = grid.gamma.dot(src), grid.gamma.dot(out)
    assert abs(after - before) <= 1e-10 * abs(before)
    sm.destroy()
    grid.destroy()


# -- 3. symmetry -----------------------------------------------------------------------
@pytest.mark.parametrize("cells,periodic", [([32, 16], [1, 0]), ([16, 8], [0, 0]),
                                            ([24], [0]), ([8, 8, 8], [1, 0, 0])])
def test_matrix_symmetric(cells, periodic):
    grid = make_grid(cells, periodic, upper=[TWO_PI, 3.0, 2.0][:len(cells)])
    sm = HelmholtzSmoother(grid, 0.7, levels=2)
    diff = sm.mat.copy()
    diff.transpose()
    diff.axpy(-1.0, sm.mat)
    assert diff.norm(PETSc.NormType.INFINITY) <= 1e-14 * sm.mat.norm(PETSc.NormType.INFINITY)
    diff.destroy()
    sm.destroy()
    grid.destroy()


@pytest.mark.parametrize("cells,periodic,levels", [([32, 16], [1, 0], 3), ([16, 8], [0, 0], 2),
                                                   ([8, 8, 8], [1, 0, 0], 2), ([40], [0], 1)])
def test_gamma_smoother_symmetric(cells, periodic, levels):
    grid = make_grid(cells, periodic)
    sm = HelmholtzSmoother(grid, 0.5, levels=levels, rtol=1e-12)
    u, v = grid.global_vec(), grid.global_vec()
    rng = np.random.default_rng(7 + grid.comm.getRank())
    grid.owned(u)[...] = rng.standard_normal(grid.owned_shape)
    grid.owned(v)[...] = rng.standard_normal(grid.owned_shape)
    lhs, rhs = gamma_pair(sm, grid, u, v)
    assert abs(lhs - rhs) <= 1e-9 * max(abs(lhs), abs(rhs))
    sm.destroy()
    grid.destroy()


# -- 4. MG efficiency ------------------------------------------------------------------
def test_mg_iterations_cold_and_warm():
    grid = make_grid([128, 128], [1, 0])
    sm = HelmholtzSmoother(grid, 0.3927, levels=5, rtol=1e-10)
    if grid.comm.getSize() <= 4:
        assert sm.levels == 5  # coarsest 8 × 9 nodes: no level cap at ≤ 4 ranks
    src = hash_field(grid)
    out = smooth(sm, grid, src)
    cold = sm.last_iterations
    assert 0 < cold <= 10
    grid.owned(src)[...] *= 1.0 + 1e-3 * np.cos(grid.owned_mesh()[0])
    smooth(sm, grid, src, guess=out)
    warm = sm.last_iterations
    assert warm < cold
    sm.destroy()
    grid.destroy()


@pytest.mark.parametrize("alpha", [0.1, 0.4, 1.6])
def test_mg_iterations_bounded_in_alpha(alpha):
    grid = make_grid([128, 128], [1, 0])
    sm = HelmholtzSmoother(grid, alpha, levels=5, rtol=1e-10)
    smooth(sm, grid, hash_field(grid))
    assert 0 < sm.last_iterations <= 12
    sm.destroy()
    grid.destroy()


# -- 5. options ------------------------------------------------------------------------
def test_prefix_options_override_defaults():
    grid = make_grid([32, 16], [1, 0])
    opts = PETSc.Options()
    opts.setValue("smooth_ksp_type", "gmres")
    try:
        sm = HelmholtzSmoother(grid, 0.4, levels=3)
    finally:
        opts.delValue("smooth_ksp_type")
    assert sm.ksp.getType() == "gmres"
    assert sm.ksp.getPC().getType() == "mg"
    sm.destroy()
    # defaults are not left behind in the options database
    sm = HelmholtzSmoother(grid, 0.4, levels=3)
    assert sm.ksp.getType() == "cg"
    for name in ("smooth_ksp_type", "smooth_pc_type", "smooth_pc_mg_levels"):
        assert not opts.hasName(name)
    sm.destroy()
    grid.destroy()


def test_other_prefix_and_pc():
    grid = make_grid([32, 16], [1, 0])
    opts = PETSc.Options()
    opts.setValue("other_pc_type", "jacobi")
    try:
        sm = HelmholtzSmoother(grid, 0.4, levels=3, rtol=1e-12, prefix="other_")
    finally:
        opts.delValue("other_pc_type")
    assert sm.ksp.getPC().getType() == "jacobi"
    src = mode(grid, (1, 1))
    out = smooth(sm, grid, src)
    want = src.duplicate()
    src.copy(want)
    want.scale(1.0 / (1.0 + 0.16 * wall_symbol(grid, (1, 1))))
    assert max_rel_err(grid, out, want) <= 1e-8
    sm.destroy()
    grid.destroy()


@pytest.mark.parametrize("alpha", [0.0, -0.1])
def test_alpha_must_be_positive(alpha):
    grid = make_grid([16, 8], [1, 0])
    with pytest.raises(ValueError):
        HelmholtzSmoother(grid, alpha)
    grid.destroy()


# -- 6. rank agreement -----------------------------------------------------------------
@pytest.mark.parametrize("cells,periodic,levels", [([64, 32], [1, 0], 4), ([16, 8, 8], [1, 0, 0], 2),
                                                   ([96], [0], 3), ([64, 32], [0, 1], 1)])
@parallel_only
def test_parallel_matches_serial(cells, periodic, levels):
    grid = make_grid(cells, periodic)
    ref = make_grid(cells, periodic, comm=PETSc.COMM_SELF)
    results = []
    for g in (grid, ref):
        sm = HelmholtzSmoother(g, 0.45, levels=levels, rtol=1e-13)
        results.append(smooth(sm, g, hash_field(g)))
        sm.destroy()
    full = ref.owned(results[1])
    sl = tuple(slice(s, e) for s, e in reversed(grid.ranges))
    mine = grid.owned(results[0])
    err = np.max(np.abs(mine - full[sl]), initial=0.0)
    err = grid.comm.tompi4py().allreduce(float(err), op=_max())
    assert err <= 1e-10 * np.max(np.abs(full))
    grid.destroy()
    ref.destroy()


# -- 7. exact solvers: fft (FFT + Thomas) and cholesky ----------------------------------
EXACT_GRIDS = [  # cells, periodic, MG levels of the reference
    ([48], [0], 4),
    ([32], [1], 3),
    ([64, 32], [1, 0], 4),
    ([32, 16], [1, 1], 3),
    ([16, 16, 8], [1, 1, 0], 2),
]


@pytest.mark.parametrize("solver", ["fft", "cholesky"])
@pytest.mark.parametrize("cells,periodic,levels", EXACT_GRIDS)
def test_exact_solver_matches_mg(cells, periodic, levels, solver):
    grid = make_grid(cells, periodic, upper=[TWO_PI, 5.0, 3.0][:len(cells)])
    src = hash_field(grid)
    ref = HelmholtzSmoother(grid, 0.45, levels=levels, rtol=1e-14)
    want = smooth(ref, grid, src)
    sm = HelmholtzSmoother(grid, 0.45, levels=levels, solver=solver)
    assert sm.solver == solver and sm.ksp.getType() == "preonly"
    got = smooth(sm, grid, src, guess=hash_field(grid, salt=1.0))  # the guess is ignored
    assert max_rel_err(grid, got, want) <= 1e-12
    assert sm.last_iterations == 1
    # the residual of M x = Γ b itself, relative to |M| |x|
    r, rhs = grid.global_vec(), grid.global_vec()
    sm.mat.mult(got, r)
    rhs.pointwiseMult(grid.gamma, src)
    r.axpy(-1.0, rhs)
    inf = PETSc.NormType.INFINITY
    assert r.norm(inf) <= 1e-14 * sm.mat.norm(inf) * got.norm(inf)
    for obj in (r, rhs, sm, ref, grid):
        obj.destroy()


@pytest.mark.parametrize("solver", ["fft", "cholesky"])
@pytest.mark.parametrize("cells,periodic,upper,ks", [
    ([32, 16], [1, 0], [TWO_PI, 3.0], (2, 3)),
    ([32, 16], [1, 0], [TWO_PI, 3.0], (0, 16)),   # z Nyquist mode
    ([16], [0], [2.5], (5,)),
    ([8, 8, 8], [1, 1, 0], [TWO_PI, TWO_PI, 2.0], (1, 4, 2)),
    ([24, 12], [1, 1], [TWO_PI, TWO_PI], (5, 6)),
])
def test_exact_solver_eigenmode(cells, periodic, upper, ks, solver):
    grid = make_grid(cells, periodic, upper)
    alpha = 0.4
    sm = HelmholtzSmoother(grid, alpha, solver=solver)
    src = mode(grid, ks)
    out = smooth(sm, grid, src)
    want = src.duplicate()
    src.copy(want)
    want.scale(1.0 / (1.0 + alpha ** 2 * wall_symbol(grid, ks)))
    assert max_rel_err(grid, out, want) <= 1e-13
    sm.destroy()
    grid.destroy()


@pytest.mark.parametrize("solver", ["fft", "cholesky"])
@pytest.mark.parametrize("cells,periodic", [([40], [0]), ([64, 32], [1, 0]),
                                            ([16, 16, 8], [1, 1, 0])])
def test_exact_gamma_smoother_symmetric(cells, periodic, solver):
    """<ΓAu, w> = <u, ΓAw> to 1e-14 relative, and Σγ Au = Σγ u."""
    grid = make_grid(cells, periodic)
    sm = HelmholtzSmoother(grid, 0.5, solver=solver)
    u, w = hash_field(grid), hash_field(grid, salt=3.3)
    au = smooth(sm, grid, u)
    assert abs(grid.gamma.dot(au) - grid.gamma.dot(u)) <= 1e-14 * grid.gamma.dot(u)
    lhs, rhs = gamma_pair(sm, grid, u, w)
    assert abs(lhs - rhs) <= 1e-14 * max(abs(lhs), abs(rhs))
    sm.destroy()
    grid.destroy()


def test_solver_selection():
    walls_z = make_grid([32, 16], [1, 0])
    walls_yz = make_grid([16, 8, 8], [1, 0, 0])
    assert resolve_solver("auto", walls_z) == "fft"
    assert resolve_solver("auto", walls_yz) == "mg"
    assert resolve_solver("mg", walls_yz) == "mg"
    with pytest.raises(ValueError, match="smoothing.solver = fft"):
        HelmholtzSmoother(walls_yz, 0.4, solver="fft")
    with pytest.raises(ValueError, match="one of"):
        HelmholtzSmoother(walls_z, 0.4, solver="lu")
    sm = HelmholtzSmoother(walls_z, 0.4, levels=3, solver="auto")
    assert sm.solver == "fft" and sm.ksp.getPC().getType() == "python"
    sm.destroy()
    sm = HelmholtzSmoother(walls_yz, 0.4, levels=2, solver="auto")
    assert sm.solver == "mg" and sm.ksp.getPC().getType() == "mg"
    sm.destroy()
    walls_z.destroy()
    walls_yz.destroy()


def test_cholesky_options():
    grid = make_grid([32, 16], [1, 0])
    opts = PETSc.Options()
    sm = HelmholtzSmoother(grid, 0.4, solver="cholesky")
    pc = sm.ksp.getPC()
    assert pc.getType() == "cholesky"
    if grid.comm.getSize() > 1:
        assert pc.getFactorSolverType() == "mumps"
    for name in ("smooth_ksp_type", "smooth_pc_type", "smooth_pc_factor_mat_ordering_type",
                 "smooth_pc_factor_mat_solver_type"):
        assert not opts.hasName(name)
    sm.destroy()
    opts.setValue("smooth_pc_factor_mat_solver_type", "mumps")
    try:
        sm = HelmholtzSmoother(grid, 0.4, solver="cholesky")
    finally:
        opts.delValue("smooth_pc_factor_mat_solver_type")
    assert sm.ksp.getPC().getFactorSolverType() == "mumps"
    sm.destroy()
    grid.destroy()


@pytest.mark.parametrize("overrides,ok", [
    (dict(smoothing_solver="fft"), True),
    (dict(smoothing_solver="auto"), True),
    (dict(smoothing_solver="fft", grid_periodic="[false, false]"), False),
    (dict(smoothing_solver="fft", grid_periodic="[false, false]", smoothing_alpha=0), True),
])
def test_case_key(overrides, ok):
    from conftest import load
    from hpm_petsc.errors import CaseError
    if ok:
        assert load("conveyor_belt_small.yaml", **overrides).smoothing.solver \
            == overrides["smoothing_solver"]
        return
    with pytest.raises(CaseError) as info:
        load("conveyor_belt_small.yaml", **overrides)
    assert info.value.key == "-smoothing_solver"  # (the override named as given)
    assert "every direction but the last periodic" in str(info.value)


@pytest.mark.parametrize("solver", ["fft", "cholesky"])
@pytest.mark.parametrize("cells,periodic", [([128, 128], [1, 0]), ([16, 8, 8], [1, 1, 0]),
                                            ([96], [0])])
@parallel_only
def test_exact_parallel_matches_serial(cells, periodic, solver):
    """fft: the same answer as one rank, bit for bit — with the modes shared out among the
    ranks when only the wall direction is split (smoothing_fft._ModeSplit), else on the
    gathered field."""
    from hpm_petsc.smoothing_fft import mode_split_applicable
    grid = make_grid(cells, periodic)
    ref = make_grid(cells, periodic, comm=PETSc.COMM_SELF)
    results = []
    for g in (grid, ref):
        sm = HelmholtzSmoother(g, 0.45, solver=solver)
        if solver == "fft" and g is grid:
            split = sm.ksp.getPC().getPythonContext().split
            assert (split is not None) == mode_split_applicable(grid)
            assert mode_split_applicable(grid) == (len(cells) > 1 and all(
                q == 1 for q in grid.da.getProcSizes()[:-1]))
        results.append(smooth(sm, g, hash_field(g)))
        sm.destroy()
    full = ref.owned(results[1])
    sl = tuple(slice(s, e) for s, e in reversed(grid.ranges))
    mine = grid.owned(results[0])
    err = np.max(np.abs(mine - full[sl]), initial=0.0)
    err = grid.comm.tompi4py().allreduce(float(err), op=_max())
    if solver == "fft":
        assert err == 0.0  # the same computation on the same gathered field
    else:
        assert err <= 1e-13 * np.max(np.abs(full))
    grid.destroy()
    ref.destroy()


@pytest.mark.parametrize("solver", ["mg", "fft", "cholesky"])
@pytest.mark.parametrize("cells,periodic,upper,ks,alphas", [
    ([32, 16], [1, 0], [TWO_PI, 3.0], (2, 3), (0.9, 0.1)),
    ([32, 16], [1, 0], [TWO_PI, 3.0], (5, 1), (0.0, 0.3)),
    ([8, 8, 8], [1, 1, 0], [TWO_PI, TWO_PI, 2.0], (1, 3, 2), (0.6, 0.6, 0.05)),
])
def test_anisotropic_alpha_eigenmode(cells, periodic, upper, ks, alphas, solver):
    """One α per direction (smoothing.alpha_horizontal): a grid mode is scaled by
    1/(1 + Σ_a α_a² λ_a), λ_a the direction's Laplacian eigenvalue (1e-10 for MG at rtol
    1e-13, 1e-13 exact); ΓA stays symmetric (the force stays the gradient of E)."""
    grid = make_grid(cells, periodic, upper)
    sm = HelmholtzSmoother(grid, list(alphas), levels=2 if solver == "mg" else 1, rtol=1e-13,
                           solver=solver)
    src = mode(grid, ks)
    out = smooth(sm, grid, src)
    lam = [wall_symbol(grid, tuple(k if b == a else 0 for b, k in enumerate(ks)))
           for a in range(len(ks))]
    want = src.duplicate()
    src.copy(want)
    want.scale(1.0 / (1.0 + sum(al * al * la for al, la in zip(alphas, lam))))
    assert max_rel_err(grid, out, want) <= (1e-10 if solver == "mg" else 1e-13)
    u, w = hash_field(grid), hash_field(grid, salt=3.3)
    lhs, rhs = gamma_pair(sm, grid, u, w)
    assert abs(lhs - rhs) <= 1e-11 * max(abs(lhs), abs(rhs))
    sm.destroy()
    grid.destroy()
