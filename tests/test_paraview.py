"""ParaView indexes (issue 10, item 1): fields.xdmf and particles.xdmf, read back through VTK's
XDMF reader (ParaView's "XDMF Reader"), give the run's HDF5 data value for value — array names,
shapes, mesh geometry and times — in 1D, 2D, a 2.5D slice and 3D."""
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest
import pyvista as pv
import yaml
from conftest import PETSc, load
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline
from vtkmodules.vtkIOXdmf2 import vtkXdmfReader

from hpm_petsc.io.fields import read_fields
from hpm_petsc.run import run_case

FIELD_TIMES = "[0.5, 1.0]"
RUNS = {
    "1d": ("hydrostatic_column.yaml", dict(time_steps=20, output_field_times="[0.0, 0.1, 0.2]")),
    "2d": ("conveyor_belt_small.yaml", dict(time_steps=100, output_field_times=FIELD_TIMES)),
    "2.5d": ("geostrophic_balance_small.yaml",
             dict(time_steps=20, output_field_times="[0.1, 0.2]")),
    "3d": ("rotating_conveyor_belt_small.yaml",
           dict(time_steps=50, output_field_times=FIELD_TIMES)),
}
COMPONENTS = {1: ("w",), 2: ("u", "w"), 3: ("u", "v", "w")}


def run(name, outdir):
    case_file, kw = RUNS[name]
    case = load(case_file, output_plots="false", output_progress="false", **kw)
    return run_case(case, outdir, PETSc.COMM_WORLD, say=lambda *a: None)


def read_xdmf(path):
    """[(time, points (n, 3), {array name: values}, dataset)] for every time of the index."""
    reader = vtkXdmfReader()
    reader.SetFileName(str(path))
    reader.UpdateInformation()
    info = reader.GetOutputInformation(0)
    times = info.Get(vtkStreamingDemandDrivenPipeline.TIME_STEPS())
    out = []
    for t in times:
        reader.UpdateTimeStep(t)
        data = pv.wrap(reader.GetOutputDataObject(0)).copy()
        arrays = {k: np.array(data.point_data[k]) for k in data.point_data.keys()}
        out.append((t, np.array(data.points), arrays, data))
    return out


def expected_nodes(f):
    """Node coordinates in fields.h5 order ((z, y, x) C order) mapped onto (X, Y, Z)."""
    nodes, lower, upper = f["nodes"], f["lower"], f["upper"]
    cells = np.where(f["periodic"], nodes, nodes - 1)
    axes = [lower[a] + (upper[a] - lower[a]) / cells[a] * np.arange(nodes[a])
            for a in range(len(nodes))]
    grids = np.meshgrid(*axes[::-1], indexing="ij")[::-1]   # x, (y,) z, each (z, y, x)
    pts = np.zeros((int(np.prod(nodes)), 3))
    for a, g in enumerate(grids):
        pts[:, a] = g.ravel()
    return pts


def node_volumes(f):
    nodes = f["nodes"]
    d = len(nodes)
    cells = np.where(f["periodic"], nodes, nodes - 1)
    h = (f["upper"] - f["lower"]) / cells
    gamma = np.ones(tuple(nodes[::-1]))
    for a in range(d):
        w = np.full(nodes[a], h[a])
        if not f["periodic"][a]:
            w[[0, -1]] *= 0.5
        shape = [1] * d
        shape[d - 1 - a] = nodes[a]
        gamma = gamma * w.reshape(shape)
    return gamma


def check_hdf_references(index):
    """Every HDF DataItem names an existing dataset with the declared Dimensions and type."""
    root = ET.parse(index).getroot()
    assert root.tag == "Xdmf"
    items = [e for e in root.iter("DataItem") if e.get("Format") == "HDF"]
    assert items
    for e in items:
        file_name, dataset = e.text.strip().split(":")
        assert "/" not in file_name  # relative to the index: the run directory can move
        with h5py.File(index.parent / file_name, "r") as fh:
            d = fh[dataset]
            assert tuple(int(n) for n in e.get("Dimensions").split()) == d.shape
            assert int(e.get("Precision")) == d.dtype.itemsize
    return items


@pytest.mark.parametrize("name", list(RUNS))
def test_xdmf_indexes_read_back_the_run(shared_tmp, name):
    s = run(name, shared_tmp)
    assert s["status"] == "ok"
    f = read_fields(shared_tmp / "fields.h5")
    dim, vdim = len(f["nodes"]), s["velocity_components"]
    names = set(COMPONENTS[vdim]) | {"theta", "theta_prime", "density"}
    assert names <= set(f)
    assert np.array_equal(f["time"], yaml.safe_load(RUNS[name][1]["output_field_times"]))
    gamma = node_volumes(f)
    for index in ("fields.xdmf", "particles.xdmf"):
        check_hdf_references(shared_tmp / index)

    # grid fields: one 3D CoRectMesh per time, every time-stepped dataset, no copies
    grids = read_xdmf(shared_tmp / "fields.xdmf")
    assert np.array_equal([g[0] for g in grids], f["time"])
    pts = expected_nodes(f)
    for k, (t, points, arrays, data) in enumerate(grids):
        assert isinstance(data, pv.ImageData)
        assert data.dimensions == tuple(int(n) for n in f["nodes"]) + (1,) * (3 - dim)
        np.testing.assert_allclose(points, pts, rtol=0, atol=1e-12)
        assert set(arrays) == names
        for a in names:
            assert arrays[a].shape == (f[a][k].size,)
            assert np.array_equal(arrays[a], f[a][k].ravel()), (a, t)

    # particles: Polyvertex over particles_t<time>.h5, positions in (X, Y, Z)
    parts = read_xdmf(shared_tmp / "particles.xdmf")
    assert np.array_equal([p[0] for p in parts], f["time"])
    dt = load(RUNS[name][0]).time.dt
    for k, (t, points, arrays, data) in enumerate(parts):
        with h5py.File(shared_tmp / f"particles_t{t:g}.h5", "r") as fh:
            p = {key: np.asarray(fh[key]) for key in fh}
            assert abs(fh.attrs["time"] - t) <= 0.5 * dt
        X = p["X"].reshape(len(p["mass"]), dim)
        V = p["V"].reshape(len(p["mass"]), vdim)
        assert data.n_points == data.n_cells == len(p["mass"]) == s["particles"]
        cells = data.cells.reshape(-1, 2)  # one single-point cell per particle, in file order
        assert (cells[:, 0] == 1).all() and np.array_equal(cells[:, 1], np.arange(len(X)))
        assert np.array_equal(points[:, :dim], X) and not points[:, dim:].any()
        want = set(COMPONENTS[vdim]) | {"theta", "mass", "gid"}
        if vdim == dim > 1:
            want.add("velocity")
            assert arrays["velocity"].shape == (len(X), 3)
            assert np.array_equal(arrays["velocity"][:, :dim], V)
        assert set(arrays) == want
        for a, c in enumerate(COMPONENTS[vdim]):
            assert np.array_equal(arrays[c], V[:, a])
        for key in ("theta", "mass", "gid"):
            assert np.array_equal(arrays[key], p[key])
        # the density is the deposited mass over the node volume: Σ ρ_i γ_i = Σ m_k
        total = (f["density"][k] * gamma).sum()
        assert abs(total / p["mass"].sum() - 1) < 1e-12
    if name != "1d":  # the run moved: later times are different data, not the first again
        assert not np.array_equal(grids[0][2]["u"], grids[-1][2]["u"])
        assert not np.array_equal(parts[0][1], parts[-1][1])


def test_no_field_times_no_index(shared_tmp):
    case = load("conveyor_belt_small.yaml", time_steps=5, output_field_times="[]",
                output_plots="false", output_progress="false")
    run_case(case, shared_tmp, PETSc.COMM_WORLD, say=lambda *a: None)
    PETSc.COMM_WORLD.tompi4py().Barrier()
    assert not any((shared_tmp / n).exists()
                   for n in ("fields.xdmf", "particles.xdmf", "particles_vertices.h5"))
    assert not list(shared_tmp.glob("particles_t*.h5"))
