"""Particle state (X, V, mass, θ, gid) written in parallel through PETSc's HDF5 viewer.

Each field becomes a dataset of the global length (vector fields with the block size as the
last dimension), ordered by rank; `gid` restores the particle identity for a restart.
"""
import h5py
import numpy as np
from petsc4py import PETSc

FIELDS = ("X", "V", "mass", "theta", "gid")


def write_particles(path, particles, time, step):
    comm = particles.grid.comm
    viewer = PETSc.ViewerHDF5().create(path, mode=PETSc.Viewer.Mode.WRITE, comm=comm)
    try:
        for name in FIELDS:
            with particles.fields(name) as arr:
                data = np.ascontiguousarray(arr, dtype=PETSc.RealType).ravel()
                bs = arr.shape[1] if arr.ndim == 2 else 1
                vec = PETSc.Vec().createWithArray(data, bsize=bs, comm=comm)
                vec.setName(name)
                viewer.view(vec)
                vec.destroy()
    finally:
        viewer.destroy()
    if comm.getRank() == 0:
        with h5py.File(path, "a") as fh:
            fh.attrs["time"] = time
            fh.attrs["step"] = step
            fh.attrs["dim"] = particles.dim
    comm.tompi4py().Barrier()


def read_particles(path):
    """All particles sorted by gid: dict of arrays (serial helper for tests and restarts)."""
    with h5py.File(path, "r") as fh:
        data = {k: np.asarray(fh[k]) for k in FIELDS}
        attrs = dict(fh.attrs)
    order = np.argsort(data["gid"].ravel())
    out = {k: (v[order] if v.shape[0] == order.shape[0] else v) for k, v in data.items()}
    out["attrs"] = attrs
    return out
