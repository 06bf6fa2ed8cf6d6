"""Particles.sort_by_cell (integrator.sort_every): reordering each rank's particles by cell
changes the order of the sums in the deposit and nothing else — the run agrees with the
unsorted one to round-off, particle by particle (by gid), and the order really changed."""
import json

import numpy as np

from conftest import PETSc, load
from hpm_petsc.io.state import read_particles
from hpm_petsc.kernels.particle_mesh import cell_order
from hpm_petsc.run import run_case

QUIET = dict(output_progress="false", output_plots="false", output_field_times="[]")


def test_cell_order_is_a_stable_counting_sort():
    rng = np.random.default_rng(3)
    X = rng.uniform(0.0, 1.0, (500, 2)) * [4.0, 3.0]
    X[7] = [np.nan, 1.0]          # non-finite and outside: the nearest end cell
    X[8] = [5.0, -1.0]
    lo, inv_h, cells = np.zeros(2), np.array([2.0, 2.0]), np.array([8, 6])
    order = np.empty(500, dtype=np.int64)
    assert cell_order(X, lo, inv_h, cells, order)
    j = np.clip(np.nan_to_num(np.floor(X * inv_h), nan=0.0), 0, cells - 1).astype(int)
    key = j[:, 1] * cells[0] + j[:, 0]
    assert np.array_equal(order, np.argsort(key, kind="stable"))
    Xs = X[order].copy()
    assert not cell_order(Xs, lo, inv_h, cells, order)  # sorted already: the identity
    assert np.array_equal(order, np.arange(500))


def test_sorting_by_cell_changes_no_value(shared_tmp):
    runs = {}
    for every in (0, 1):
        out = shared_tmp / f"sort{every}"
        if PETSc.COMM_WORLD.getRank() == 0:
            out.mkdir()
        PETSc.COMM_WORLD.tompi4py().Barrier()
        case = load("conveyor_belt_small.yaml", time_steps=60, integrator_sort_every=every,
                    heating_Q0=5, heating_period=4, output_every=60, **QUIET)
        run_case(case, out, PETSc.COMM_WORLD, say=lambda *a: None)
        runs[every] = (read_particles(out / "particles_final.h5"),
                       json.loads((out / "summary.json").read_text()))
    (a, sa), (b, sb) = runs[0], runs[1]
    assert np.array_equal(a["gid"], b["gid"])
    for key in ("X", "V", "theta"):  # the rank-agreement tolerance: the same sums reordered
        scale = np.abs(a[key]).max()
        assert np.abs(a[key] - b[key]).max() <= 1e-10 * scale, key
    assert np.abs(a["V"]).max() > 1e-4  # the heating moved the fluid
    assert sb["stage_times_s"].get("sort", 0.0) > 0.0 and "sort" not in sa["stage_times_s"]
