"""The Lagrangian particles {X_k, v_k, m_k, θ_k}: a BASIC DMSwarm distributed like the DMDA.

PETSc ≤ 3.20 loses particles when a PIC swarm migrates on a periodic DMDA, so the owner rank
of every particle is computed here from the DMDA ownership ranges, written to DMSwarm_rank,
and the swarm migrated with DMSwarmMigrate(remove_sent_points=True).

Field arrays are only ever used inside `with particles.fields(...)`: getField/restoreField
are paired, and no numpy view outlives a restore or a migration.
"""
from contextlib import contextmanager

import numpy as np
from petsc4py import PETSc

from .kernels.particle_mesh import cell_order, outside_indices, owner_cells

VECTOR_FIELDS = ("X", "V", "A")   # position, velocity, acceleration (d components; V has
                                  # vdim = 3 in a 2.5D slice)
SCALAR_FIELDS = ("mass", "theta")
ID_FIELD = "gid"                  # global particle id, stored as a real (exact below 2^53)


class OutsideGrid(Exception):
    """A particle outside the grid (index on this rank, −1 if on another rank)."""

    def __init__(self, index):
        self.index = index


class Particles:
    def __init__(self, grid, vdim=None, extra_vector_fields=(), extra_scalar_fields=()):
        self.grid = grid
        self.dim = grid.dim
        self.vdim = int(vdim or grid.dim)
        self.vector_fields = VECTOR_FIELDS + tuple(extra_vector_fields)
        self.scalar_fields = SCALAR_FIELDS + tuple(extra_scalar_fields)
        self._width = {name: self.dim for name in self.vector_fields}
        self._width["V"] = self.vdim
        sw = PETSc.DMSwarm().create(comm=grid.comm)
        sw.setDimension(self.dim)
        sw.setType(PETSc.DMSwarm.Type.BASIC)
        sw.initializeFieldRegister()
        for name in self.vector_fields:
            sw.registerField(name, self._width[name])
        for name in self.scalar_fields + (ID_FIELD,):
            sw.registerField(name, 1)
        sw.finalizeFieldRegister()
        sw.setLocalSizes(0, 16)
        self.swarm = sw
        self.rank = grid.comm.getRank()
        self._cell = np.zeros((0, self.dim), dtype=np.int64)
        self._outside = np.zeros(0, dtype=np.int64)  # migrate's index buffer

    # -- field access --------------------------------------------------------------------
    @contextmanager
    def fields(self, *names):
        """Views of the named fields: vector fields as (n, d), scalars as (n,)."""
        arrays = []
        try:
            for name in names:
                arr = self.swarm.getField(name)
                arrays.append(arr.reshape(-1, self._width[name]) if name in self._width
                              else arr.reshape(-1))
            yield arrays if len(arrays) > 1 else arrays[0]
        finally:
            for name in names[:len(arrays)]:
                self.swarm.restoreField(name)

    @property
    def local_size(self):
        return self.swarm.getLocalSize()

    @property
    def global_size(self):
        return self.swarm.getSize()

    # -- creation ------------------------------------------------------------------------
    def add(self, X, V, mass, theta, gid):
        """Append particles (arrays for the particles this rank keeps; all must be owned)."""
        n = X.shape[0]
        n0 = self.local_size
        self.swarm.setLocalSizes(n0 + n, 16)
        with self.fields("X", "V", "A", "mass", "theta", ID_FIELD) as (x, v, a, m, th, ids):
            x[n0:] = X.reshape(n, self.dim)
            v[n0:] = V.reshape(n, self.vdim)
            a[n0:] = 0.0
            m[n0:] = mass
            th[n0:] = theta
            ids[n0:] = gid

    def owners(self, X):
        """Owner ranks of positions X (n, d); raises OutsideGrid for a particle off the grid."""
        g = self.grid
        if self._cell.shape[0] != X.shape[0]:
            self._cell = np.zeros((X.shape[0], self.dim), dtype=np.int64)
        bad = owner_cells(X, g.lower, g.inv_h, g.cells, g.periodic, self._cell)
        if bad >= 0:
            raise OutsideGrid(bad)
        return g.owner_rank(self._cell)

    def migrate(self):
        """Send every particle to the rank that owns its cell.  Returns how many were outside
        their rank's cells.  Collective; every rank takes the same path (allreduce decisions);
        a particle off the grid raises OutsideGrid on every rank.

        One compiled pass finds the particles outside this rank's cells; only they get an owner
        computed (the others keep this rank in DMSwarm_rank), so a step in which a handful of
        particles cross costs one pass over X, not three."""
        comm = self.grid.comm
        if comm.getSize() == 1:
            return 0
        g = self.grid
        mpi = comm.tompi4py()
        with self.fields("X") as X:
            if self._outside.shape[0] < X.shape[0]:
                self._outside = np.zeros(X.shape[0], dtype=np.int64)
            c = outside_indices(X, g.lower, g.inv_h, g.cells, g.periodic, g.cell_first,
                                g.cell_last, self._outside)
            which = self._outside[:c].copy()
            leaving = X[which]
        total = mpi.allreduce(c)
        if total == 0:
            return 0
        bad = -1
        try:
            dest = self.owners(leaving)
        except OutsideGrid as exc:
            bad = int(which[exc.index])
        if mpi.allreduce(1 if bad >= 0 else 0):
            raise OutsideGrid(bad)
        r = self.swarm.getField("DMSwarm_rank")
        try:
            r[:] = self.rank
            r[which] = dest
        finally:
            self.swarm.restoreField("DMSwarm_rank")
        self.swarm.migrate(remove_sent_points=True)
        return total

    def sort_by_cell(self):
        """Reorder this rank's particles by cell (kernels.particle_mesh.cell_order, stable), every
        field alike: the cubic gathers and the 2D deposit then run cell by cell (cubic2d.cell_runs,
        cubic3d.cell_runs3).
        Local: no communication, no change of any particle's values.  Returns whether the
        order changed."""
        n = self.local_size
        if n < 2:
            return False
        g = self.grid
        order = np.empty(n, dtype=np.int64)
        with self.fields("X") as X:
            moved = cell_order(X, g.lower, g.inv_h, g.cells, order)
        if not moved:
            return False
        # every field but DMSwarm_pid (a PetscInt64 that petsc4py 3.18 cannot view; unused)
        for name in self.vector_fields + self.scalar_fields + (ID_FIELD, "DMSwarm_rank"):
            arr = self.swarm.getField(name)
            try:
                flat = arr.reshape(n, -1)
                flat[...] = flat[order]
            finally:
                self.swarm.restoreField(name)
        return True

    def destroy(self):
        self.swarm.destroy()
