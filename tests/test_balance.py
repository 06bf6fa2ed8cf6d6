"""grid.balance: the vertical direction shared among the ranks by the initial particles per
layer (grid.balanced_ranges, hydrostatic.layer_weights) instead of by nodes.  The split
changes which rank holds what and nothing else: the run agrees with one rank to round-off, with
the multigrid and the fft smoothers, and the particles per rank come out closer to equal."""
import numpy as np
import pytest

from conftest import PETSc, load, parallel_only
from hpm_petsc.grid import balanced_ranges
from hpm_petsc.initialisation.hydrostatic import layer_weights
from hpm_petsc.io.diagnostics import read_diagnostics
from hpm_petsc.run import Run, run_case

QUIET = dict(output_progress="false", output_plots="false", output_field_times="[]")


@pytest.mark.parametrize("parts", [2, 3, 5])
def test_balanced_ranges_share_the_weight(parts):
    """Empty bottom and top layers (as in the belt): every part holds its share of the weight
    to within one layer's, has at least the minimum of nodes, and the parts cover the nodes."""
    w = np.r_[np.zeros(10), np.full(117, 16.0), 0.0, 0.0]  # 128 cells on 129 nodes
    sizes = balanced_ranges(w[:128], 129, parts)
    assert sum(sizes) == 129 and min(sizes) >= 4
    edges = np.r_[0, np.cumsum(sizes)]
    share = [w[a:b].sum() for a, b in zip(edges, edges[1:])]
    assert max(abs(s - w.sum() / parts) for s in share) <= 16.0
    plain = np.array_split(np.arange(129), parts)  # PETSc's own split, by nodes
    assert max(share) < max(w[p].sum() for p in plain)


def test_balanced_ranges_keep_the_minimum():
    """All the weight in the first layers: the later parts get the minimum of nodes, not
    none; one part, no weight or too few nodes: no ranges (PETSc's own split stays)."""
    w = np.r_[np.full(3, 1.0), np.zeros(20)]
    assert balanced_ranges(w, 24, 3) == [4, 4, 16]
    assert balanced_ranges(w, 24, 1) is None
    assert balanced_ranges(np.zeros(23), 24, 2) is None
    assert balanced_ranges(w, 7, 2) is None


def test_layer_weights_count_the_lattice():
    """The weights are the initial particles per vertical cell layer (counted on a run's
    particles), horizontal lattice points aside."""
    case = load("conveyor_belt_small.yaml", **QUIET)
    w = layer_weights(case)
    run = Run(case, PETSc.COMM_SELF)
    with run.particles.fields("X", "mass") as (X, m):
        z = X[m > 0, -1]
    dz = (case.grid.upper[-1] - case.grid.lower[-1]) / case.grid.cells[-1]
    per_layer = np.bincount(np.floor(z / dz).astype(int), minlength=case.grid.cells[-1])
    run.destroy()
    assert w.shape == (32,) and w[0] == 0 and w[-1] == 0 and w.max() == 4
    np.testing.assert_array_equal(per_layer, w * case.column.per_cell * case.grid.cells[0])


def _counts(case, comm):
    run = Run(case, comm)
    counts = comm.tompi4py().allgather(run.particles.local_size)
    ranges = run.grid.da.getOwnershipRanges()[-1]
    run.destroy()
    return counts, list(ranges)


@parallel_only
@pytest.mark.parametrize("solver", ["mg", "fft"])
def test_balanced_split_agrees_with_one_rank(shared_tmp, solver):
    """The small belt with its particles above z = 2 (a third of the layers empty): the
    balanced split evens the particles per rank, and the heated run (100 steps) agrees with
    the one on COMM_SELF to round-off."""
    kw = dict(column_z_start=2.0, smoothing_solver=solver, time_steps=100, output_every=20,
              heating_period=2.0, **QUIET)
    plain, _ = _counts(load("conveyor_belt_small.yaml", **kw), PETSc.COMM_WORLD)
    case = load("conveyor_belt_small.yaml", grid_balance="true", **kw)
    even, ranges = _counts(case, PETSc.COMM_WORLD)
    assert sum(even) == sum(plain)
    assert max(even) / min(even) < max(plain) / min(plain)
    assert max(even) - min(even) <= 2 * 4 * 4 * 32  # two layers (4 levels × 4 × 32 cells)
    rank = PETSc.COMM_WORLD.getRank()
    out = {}
    for name, comm in (("world", PETSc.COMM_WORLD), (f"self{rank}", PETSc.COMM_SELF)):
        d = shared_tmp / f"{solver}_{name}"
        d.mkdir(parents=True, exist_ok=True)
        s = run_case(case, d, comm, say=lambda *a: None)
        assert s["status"] == "ok"
        PETSc.COMM_WORLD.tompi4py().Barrier()
        out[name] = read_diagnostics(d / "diagnostics.h5")
    world, self_ = out["world"], out[f"self{rank}"]
    assert world["kinetic"][-1] > 1e-8
    for k in ("kinetic", "internal", "potential", "max_speed"):
        np.testing.assert_allclose(world[k], self_[k], rtol=1e-10, atol=1e-10 * np.max(
            np.abs(self_[k])))
