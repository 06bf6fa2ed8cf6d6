"""The Eulerian grid {x_i}: a DMDA with one dof per node, stencil width 2, uniform spacing.

Node i of direction a sits at lower[a] + i·Δ_a.  Periodic directions have `cells` nodes,
wall directions `cells + 1` (both walls are nodes).  Direction order is x, (y,) z: the last
direction is vertical.  This module is plumbing: it knows PETSc, not physics.
"""
import numpy as np
from petsc4py import PETSc

STENCIL_WIDTH = 2  # cubic B-splines touch two nodes either side of the particle's cell


def balanced_ranges(weights, nodes, parts, least=2 * STENCIL_WIDTH):
    """Nodes per part (a DMDA's ownership ranges in one direction) for `parts` consecutive
    parts of `nodes` nodes with about equal total weight (weights: one per node), each at
    least `least` nodes: part r ends where the running weight first reaches r/parts of the
    total, moved as little as the minimum size needs."""
    w = np.zeros(nodes)
    w[:len(weights)] = np.asarray(weights, dtype=float)[:nodes]
    if parts <= 1 or nodes < parts * least or not w.sum() > 0.0:
        return None
    run = np.cumsum(w)
    ends = [int(np.searchsorted(run, r * run[-1] / parts)) + 1 for r in range(1, parts)]
    ends = [min(max(e, (r + 1) * least), nodes - (parts - 1 - r) * least)
            for r, e in enumerate(ends)]
    for r in range(1, len(ends)):
        ends[r] = max(ends[r], ends[r - 1] + least)
    edges = [0] + ends + [nodes]
    return [b - a for a, b in zip(edges, edges[1:])]


class Grid:
    def __init__(self, comm, lower, upper, cells, periodic, order=3, layer_weights=None):
        """layer_weights: optional weight of each cell layer of the last direction (e.g. the
        initial particles per layer); with more than one rank in that direction, its
        ownership ranges are chosen to balance them (balanced_ranges) instead of nodes."""
        self.comm = comm
        self.dim = len(cells)
        self.order = int(order)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.periodic = np.asarray(periodic, dtype=np.int64)
        B = PETSc.DM.BoundaryType
        nodes = [c if p else c + 1 for c, p in zip(cells, periodic)]
        da = PETSc.DMDA().create(dim=self.dim, dof=1, sizes=tuple(nodes),
                                 boundary_type=tuple(B.PERIODIC if p else B.NONE for p in periodic),
                                 stencil_type=PETSc.DMDA.StencilType.BOX,
                                 stencil_width=STENCIL_WIDTH, comm=comm, setup=False)
        da.setFromOptions()
        da.setUp()
        if layer_weights is not None:
            da = self._balanced(da, layer_weights, nodes, periodic, comm)
        self.da = da
        self.nnodes = np.array(da.getSizes(), dtype=np.int64)
        self.cells = np.array([n if p else n - 1 for n, p in zip(self.nnodes, self.periodic)],
                              dtype=np.int64)
        self.h = (self.upper - self.lower) / self.cells
        self.inv_h = 1.0 / self.h
        # owned and ghosted index ranges, padded to 3 directions for the kernels
        self.ranges = da.getRanges()
        ghost = da.getGhostRanges()
        self.gs = np.zeros(3, dtype=np.int64)
        self.gm = np.ones(3, dtype=np.int64)
        for a, (s, e) in enumerate(ghost):
            self.gs[a], self.gm[a] = s, e - s
        self.owned_shape = tuple(e - s for s, e in reversed(self.ranges))  # (z, y, x) C order
        # ownership: first node of each process row, per direction
        self.proc_sizes = da.getProcSizes()
        self.proc_starts = [np.concatenate(([0], np.cumsum(r)[:-1])).astype(np.int64)
                            for r in da.getOwnershipRanges()]
        # this rank's cells [cell_first, cell_last): particles there need no migration
        self.cell_first = np.array([st for st, en in self.ranges], dtype=np.int64)
        self.cell_last = np.array([min(en, c) for (st, en), c in zip(self.ranges, self.cells)],
                                  dtype=np.int64)
        self.local = da.createLocalVec()
        self.gamma = self._gamma()

    @staticmethod
    def _balanced(da, weights, nodes, periodic, comm):
        """The same DMDA with the last direction's ownership ranges balancing `weights` (cell
        j's weight on node j; a top wall node weighs nothing)."""
        procs = da.getProcSizes()
        lz = balanced_ranges(weights, nodes[-1], procs[-1])
        ranges = [list(r) for r in da.getOwnershipRanges()]
        if lz is None or lz == ranges[-1]:
            return da
        B = PETSc.DM.BoundaryType
        new = PETSc.DMDA().create(dim=len(nodes), dof=1, sizes=tuple(nodes), proc_sizes=procs,
                                  boundary_type=tuple(B.PERIODIC if p else B.NONE
                                                      for p in periodic),
                                  stencil_type=PETSc.DMDA.StencilType.BOX,
                                  stencil_width=STENCIL_WIDTH, comm=comm,
                                  ownership_ranges=tuple(ranges[:-1]) + (tuple(lz),))
        da.destroy()
        return new

    # -- vectors -------------------------------------------------------------------------
    def global_vec(self):
        return self.da.createGlobalVec()

    def owned(self, vec):
        """Numpy view (z, y, x order) of a global Vec's owned part."""
        return vec.getArray().reshape(self.owned_shape)

    def to_local(self, gvec, lvec=None):
        """Ghosted local copy of a global Vec (INSERT; periodic ghosts filled)."""
        lvec = lvec or self.local
        self.da.globalToLocal(gvec, lvec, addv=PETSc.InsertMode.INSERT_VALUES)
        return lvec

    def add_local_to_global(self, lvec, gvec):
        """gvec ← Σ over ranks of the ghosted contributions (ADD_VALUES)."""
        gvec.set(0.0)
        self.da.localToGlobal(lvec, gvec, addv=PETSc.InsertMode.ADD_VALUES)

    # -- geometry ------------------------------------------------------------------------
    def node_coordinates(self):
        """Per direction, coordinates of the owned nodes (x, y, z order)."""
        return [self.lower[a] + self.h[a] * np.arange(s, e) for a, (s, e) in enumerate(self.ranges)]

    def owned_mesh(self):
        """Coordinate arrays of the owned nodes, broadcastable to owned_shape (z, y, x)."""
        coords = self.node_coordinates()
        out = []
        for a, c in enumerate(coords):
            shape = [1] * self.dim
            shape[self.dim - 1 - a] = len(c)
            out.append(c.reshape(shape))
        return out

    def _gamma(self):
        """γ_i = ∫ ψ_i dx over the domain: Π_a Δ_a, halved per wall direction at a wall node."""
        gamma = self.global_vec()
        arr = np.ones(self.owned_shape)
        for a, (s, e) in enumerate(self.ranges):
            w = np.full(e - s, self.h[a])
            if not self.periodic[a]:
                idx = np.arange(s, e)
                w[(idx == 0) | (idx == self.nnodes[a] - 1)] *= 0.5
            shape = [1] * self.dim
            shape[self.dim - 1 - a] = e - s
            arr = arr * w.reshape(shape)
        self.owned(gamma)[...] = arr
        return gamma

    def owner_rank(self, cell):
        """MPI rank owning each particle, from its cell indices (n, d) and DMDA ownership."""
        rank = np.zeros(cell.shape[0], dtype=np.int64)
        stride = 1
        for a in range(self.dim):
            p = np.searchsorted(self.proc_starts[a], cell[:, a], side="right") - 1
            rank += p * stride
            stride *= self.proc_sizes[a]
        return rank

    def kernel_args(self):
        """The geometry arguments every particle–mesh kernel takes, in order."""
        return (self.lower, self.inv_h, self.order, self.nnodes, self.periodic, self.gs, self.gm)

    def destroy(self):
        for obj in (self.local, self.gamma, self.da):
            obj.destroy()
