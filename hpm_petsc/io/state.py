"""Particle state (X, V, mass, θ, gid) written in parallel through PETSc's HDF5 viewer.

Each field becomes a dataset of the global length (vector fields with the block size as the
last dimension), ordered by rank; `gid` restores the particle identity.  The checkpoint
(io/checkpoint.py) writes every swarm field this way under /particles and reads each rank's
part back with `load_fields`.
"""
import h5py
import numpy as np
from petsc4py import PETSc

FIELDS = ("X", "V", "mass", "theta", "gid")


def all_fields(particles):
    """Every field of the swarm that a restart needs: X, V, A, the integrator's extra vector
    fields, mass, θ, the stepper's extra scalar fields, gid."""
    return tuple(particles.vector_fields) + tuple(particles.scalar_fields) + ("gid",)


def view_fields(viewer, particles, names):
    """Write the named fields through an open PETSc HDF5 viewer (collective), at the viewer's
    current group."""
    comm = particles.grid.comm
    for name in names:
        with particles.fields(name) as arr:
            data = np.ascontiguousarray(arr, dtype=PETSc.RealType).ravel()
            bs = arr.shape[1] if arr.ndim == 2 else 1
            vec = PETSc.Vec().createWithArray(data, bsize=bs, comm=comm)
            vec.setName(name)
            viewer.view(vec)
            vec.destroy()


def field_width(particles, name):
    """Components of a field: d (V: vdim) for vector fields, 1 for scalars."""
    if name == "V":
        return particles.vdim
    return particles.dim if name in particles.vector_fields else 1


def load_fields(viewer, particles, names, local_count):
    """Replace this rank's particles by `local_count` particles read from the viewer's current
    group (collective): rank r gets the datasets' rows that follow those of ranks < r, in the
    stored order."""
    comm = particles.grid.comm
    particles.swarm.setLocalSizes(int(local_count), 16)
    for name in names:
        bs = field_width(particles, name)
        data = np.zeros(int(local_count) * bs, dtype=PETSc.RealType)
        vec = PETSc.Vec().createWithArray(data, bsize=bs, comm=comm)
        vec.setName(name)
        vec.load(viewer)
        with particles.fields(name) as arr:
            arr[...] = vec.getArray(readonly=True).reshape(arr.shape)
        vec.destroy()


def write_particles(path, particles, time, step):
    comm = particles.grid.comm
    viewer = PETSc.ViewerHDF5().create(path, mode=PETSc.Viewer.Mode.WRITE, comm=comm)
    try:
        view_fields(viewer, particles, FIELDS)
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
