"""Grid fields at chosen times, through PETSc's HDF5 viewer with time-stepped datasets.

Velocity at grid points is mass-weighted from the particles,
    u_i = Σ_k m_k u_k ψ_i(X_k) / Σ_k m_k ψ_i(X_k),
and likewise θ_i; θ′ = θ − θ(t = 0); the mass density is the deposit of the particle masses
over the node volume, ρ_i = Σ_k m_k ψ_i(X_k) / γ_i.  Datasets in fields.h5: one per component
(u, [v,] w; u, v, w in a 2.5D slice), theta, theta_prime, density, each (n_times, nodes...)
— plus `time` (written by rank 0).

At each field time the particle state goes to particles_t<time>.h5 (io.state.write_particles),
and close() writes the ParaView indexes fields.xdmf and particles.xdmf (io.paraview).
"""
import pathlib
import sys

import h5py
import numpy as np
from petsc4py import PETSc

from ..kernels.particle_mesh import deposit
from . import paraview
from .state import write_particles

COMPONENTS = {1: ("w",), 2: ("u", "w"), 3: ("u", "v", "w")}


class FieldWriter:
    def __init__(self, path, grid, particles, times, dt):
        self.path = str(path)
        self.grid = grid
        self.particles = particles
        self.times = sorted(times)
        self.dt = dt
        self.done = []
        self.theta0 = None
        self.components = COMPONENTS[particles.vdim]
        names = self.components + ("theta", "theta_prime", "density")
        self.vecs = {n: grid.global_vec() for n in names}
        for n, v in self.vecs.items():
            v.setName(n)
        self._weights = grid.global_vec()
        self.viewer = PETSc.ViewerHDF5().create(self.path, mode=PETSc.Viewer.Mode.WRITE,
                                                comm=grid.comm)
        self.viewer.pushTimestepping()
        self.outdir = pathlib.Path(self.path).parent
        self.particle_files = []  # (field time, path) per saved time

    def _weighted(self, weight_fn, out):
        g = self.grid
        local = g.local
        local.set(0.0)
        with self.particles.fields("X", "V", "mass", "theta") as (X, V, m, th):
            # the particles passed the force evaluation's bounds checks at this same state
            deposit(X, weight_fn(V, m, th), *g.kernel_args(), local.getArray())
        g.add_local_to_global(local, out)

    def snapshot_theta0(self):
        """θ on the grid at t = 0 (reference for θ′)."""
        self.theta0 = self.grid.global_vec()
        self._fields()
        self.vecs["theta"].copy(self.theta0)

    def _fields(self):
        g = self.grid
        self._weighted(lambda V, m, th: m, self._weights)
        w = g.owned(self._weights)
        mask = w > 1e-12 * (np.max(w) if w.size else 1.0)
        inv = np.where(mask, 1.0 / np.where(mask, w, 1.0), 0.0)
        for a, name in enumerate(self.components):
            self._weighted(lambda V, m, th, a=a: m * V[:, a], self.vecs[name])
            g.owned(self.vecs[name])[...] *= inv
        self._weighted(lambda V, m, th: m * th, self.vecs["theta"])
        g.owned(self.vecs["theta"])[...] *= inv
        self.vecs["density"].pointwiseDivide(self._weights, g.gamma)

    def _particle_path(self, s):
        """particles_t<s:g>.h5, or all 17 digits if two field times print alike."""
        used = {p.name for _, p in self.particle_files}
        short = self.outdir / f"particles_t{s:g}.h5"
        return short if short.name not in used else self.outdir / f"particles_t{s:.17g}.h5"

    def maybe_write(self, t):
        """Write the fields if t is one of the requested times (collective)."""
        pending = [s for s in self.times if s not in self.done and abs(s - t) <= 0.5 * self.dt]
        if not pending:
            return
        self.done.append(pending[0])
        self._fields()
        self.vecs["theta_prime"].waxpy(-1.0, self.theta0, self.vecs["theta"])
        self.viewer.setTimestep(len(self.done) - 1)
        for v in self.vecs.values():
            self.viewer.view(v)
        path = self._particle_path(pending[0])
        write_particles(str(path), self.particles, t, int(round(t / self.dt)))
        self.particle_files.append((pending[0], path))

    def close(self):
        if self.viewer is None:
            return
        self.viewer.popTimestepping()
        self.viewer.destroy()
        self.viewer = None
        comm = self.grid.comm
        if comm.getRank() == 0:
            with h5py.File(self.path, "a") as fh:
                fh.create_dataset("time", data=np.array(self.done, dtype=float))
                fh.attrs["lower"] = self.grid.lower
                fh.attrs["upper"] = self.grid.upper
                fh.attrs["nodes"] = self.grid.nnodes
                fh.attrs["periodic"] = self.grid.periodic
            if self.done:
                try:  # rank 0 only, before the barrier: an error here must not hang the rest
                    paraview.fields_index(self.path, self.outdir / "fields.xdmf")
                    paraview.particles_index(self.particle_files,
                                             self.outdir / "particles.xdmf")
                except Exception as exc:
                    sys.stderr.write(f"hpm_petsc: warning: ParaView index not written "
                                     f"({exc.__class__.__name__}: {exc})\n")
        comm.tompi4py().Barrier()
        for v in list(self.vecs.values()) + [self._weights, self.theta0]:
            if v is not None:
                v.destroy()


def read_fields(path):
    """dict name → array (n_times, [nz,] [ny,] nx) plus 'time' and grid attrs."""
    with h5py.File(path, "r") as fh:
        out = {k: np.asarray(fh[k]) for k in fh.keys()}
        out.update({k: np.asarray(v) for k, v in fh.attrs.items()})
    return out
