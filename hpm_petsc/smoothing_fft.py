"""Exact Helmholtz solve for HelmholtzSmoother (smoothing.solver = fft): a PCSHELL for KSP preonly.

Applicable when every direction but the last is periodic (the last periodic or walled; a 1D
walled column is the Thomas solve alone).  The PC receives r = Γb and returns
x = (I − α²L)⁻¹ Γ⁻¹ r: a real FFT (numpy.fft.rfftn) over the periodic directions diagonalises L
there (symbol −4/Δ² sin²(πk/n)); per Fourier mode (I − α²L) is then exactly tridiagonal in the
wall direction (mirror rows: neighbour weight 2/Δ²), solved by a Thomas sweep whose
factorisation is computed once (strictly diagonally dominant: no pivoting); all-periodic grids
divide by the symbol.  Parallel, when only the wall direction is split among the ranks (the
DMDA's choice for a slice or a 3D box on a few ranks): each rank transforms its own layers,
an all-to-all hands every rank a share of the Fourier modes over all layers for the Thomas
sweeps, and a second one brings the layers back (_ModeSplit).  Otherwise the owned blocks are
gathered to every rank (MPI Allgatherv; the grids are small) and every rank solves the whole
field (_Gather).  Either way each number is computed by the same operations as in serial, so
the results are the same as serial, bit for bit.
"""
import atexit

import numba
import numpy as np
from petsc4py import PETSc

# petsc4py 3.18 destroys objects the interpreter dropped without destroy() in PetscFinalize,
# after the interpreter is gone: a python PC then crashes (SEGV in PCReset_Python).  Every KSP
# made here is held until destroy_ksp() and destroyed at exit (while Python runs) at the latest.
_LIVE = {}


@atexit.register
def _destroy_live():
    for ksp in list(_LIVE.values()):
        ksp.destroy()
    _LIVE.clear()


def destroy_ksp(ksp):
    _LIVE.pop(id(ksp), None)
    ksp.destroy()


def fft_applicable(periodic):
    """True if every direction but the last is periodic."""
    return all(bool(p) for p in list(periodic)[:-1])


@numba.njit(cache=True)
def _thomas(d, lower, w, cp):
    """In place: d (n, M) ← T⁻¹ d for M tridiagonal systems, factorised as
    w_i = 1/(b_i − a_i cp_{i−1}), cp_i = c_i w_i; lower = a_i (the same for every mode)."""
    n, M = d.shape
    for m in range(M):
        d[0, m] *= w[0, m]
    for i in range(1, n):
        a = lower[i]
        for m in range(M):
            d[i, m] = (d[i, m] - a * d[i - 1, m]) * w[i, m]
    for i in range(n - 2, -1, -1):
        for m in range(M):
            d[i, m] -= cp[i, m] * d[i + 1, m]


class _Gather:
    """Owned blocks of a DMDA global Vec → the whole field (z, y, x order) on every rank."""

    def __init__(self, grid):
        self.mpi = grid.comm.tompi4py()
        self.shape = tuple(int(n) for n in reversed(grid.nnodes))
        ranges = [tuple((int(s), int(e)) for s, e in grid.da.getRanges())]
        self.serial = self.mpi.Get_size() == 1
        if self.serial:
            return
        ranges = self.mpi.allgather(ranges[0])
        self.blocks = [tuple(slice(s, e) for s, e in reversed(r)) for r in ranges]
        self.block_shapes = [tuple(e - s for s, e in reversed(r)) for r in ranges]
        self.counts = np.array([int(np.prod(s)) for s in self.block_shapes], dtype=np.int64)
        self.displs = np.concatenate(([0], np.cumsum(self.counts)[:-1])).astype(np.int64)
        self.mine = self.blocks[self.mpi.Get_rank()]
        self.buf = np.empty(int(self.counts.sum()))
        self.full = np.empty(self.shape)

    def all(self, owned):
        if self.serial:
            return owned.reshape(self.shape)
        from mpi4py import MPI
        self.mpi.Allgatherv(np.ascontiguousarray(owned).ravel(),
                            [self.buf, self.counts, self.displs, MPI.DOUBLE])
        for sl, shp, c, o in zip(self.blocks, self.block_shapes, self.counts, self.displs):
            self.full[sl] = self.buf[o:o + c].reshape(shp)
        return self.full

    def part(self, full):
        return full if self.serial else full[self.mine]


class _ModeSplit:
    """The wall direction split among the ranks (every other direction whole on each rank):
    its own layers' Fourier modes (nz_local, M) ↔ all layers of a contiguous share of the M
    modes (nz, M_r), by MPI Alltoallv of complex numbers."""

    def __init__(self, grid, nmodes):
        from mpi4py import MPI
        self.mpi = grid.comm.tompi4py()
        p, r = self.mpi.Get_size(), self.mpi.Get_rank()
        zs, ze = (int(v) for v in grid.da.getRanges()[-1])
        layers = self.mpi.allgather((zs, ze))
        self.nz = int(grid.nnodes[-1])
        self.zl = ze - zs
        edges = [(nmodes * q) // p for q in range(p + 1)]
        self.m0, self.m1 = edges[r], edges[r + 1]
        self.mine = self.m1 - self.m0
        shares = [edges[q + 1] - edges[q] for q in range(p)]
        # forward: to rank q my layers × its modes; from rank q its layers × my modes
        self.send_counts = np.array([self.zl * shares[q] for q in range(p)], dtype=np.int64)
        self.recv_counts = np.array([(b - a) * self.mine for a, b in layers], dtype=np.int64)
        self.send_displs = np.concatenate(([0], np.cumsum(self.send_counts)[:-1]))
        self.recv_displs = np.concatenate(([0], np.cumsum(self.recv_counts)[:-1]))
        self.edges, self.layers = edges, layers
        self.send = np.empty(int(self.send_counts.sum()), dtype=np.complex128)
        self.recv = np.empty(int(self.recv_counts.sum()), dtype=np.complex128)
        self.modes = np.empty((self.nz, self.mine), dtype=np.complex128)
        self.back = np.empty((self.zl, nmodes), dtype=np.complex128)
        self.TYPE = MPI.C_DOUBLE_COMPLEX

    def to_modes(self, local):
        """local (zl, M), this rank's layers → (nz, M_r), all layers of this rank's modes."""
        for q, (a, b) in enumerate(zip(self.edges, self.edges[1:])):
            o = self.send_displs[q]
            self.send[o:o + self.send_counts[q]] = local[:, a:b].ravel()
        self.mpi.Alltoallv([self.send, self.send_counts, self.send_displs, self.TYPE],
                           [self.recv, self.recv_counts, self.recv_displs, self.TYPE])
        for q, (a, b) in enumerate(self.layers):
            o = self.recv_displs[q]
            self.modes[a:b] = self.recv[o:o + self.recv_counts[q]].reshape(b - a, self.mine)
        return self.modes

    def to_layers(self, modes):
        """The inverse of to_modes."""
        for q, (a, b) in enumerate(self.layers):
            o = self.recv_displs[q]
            self.recv[o:o + self.recv_counts[q]] = modes[a:b].ravel()
        self.mpi.Alltoallv([self.recv, self.recv_counts, self.recv_displs, self.TYPE],
                           [self.send, self.send_counts, self.send_displs, self.TYPE])
        for q, (a, b) in enumerate(zip(self.edges, self.edges[1:])):
            o = self.send_displs[q]
            self.back[:, a:b] = self.send[o:o + self.send_counts[q]].reshape(self.zl, b - a)
        return self.back


def mode_split_applicable(grid):
    """More than one rank, all of them along the last (wall) direction, and a direction to
    transform: _ModeSplit serves the solve."""
    procs = grid.da.getProcSizes()
    return (grid.comm.getSize() > 1 and grid.dim > 1 and not grid.periodic[-1]
            and all(int(q) == 1 for q in procs[:-1]))


class FFTHelmholtz:
    """x = (I − α²L)⁻¹ b on the whole field (numpy, z, y, x order), exactly."""

    def __init__(self, grid, alpha):
        if not fft_applicable(grid.periodic):
            raise ValueError(f"the fft smoother needs every direction but the last periodic "
                             f"(grid.periodic = {[bool(p) for p in grid.periodic]})")
        d = grid.dim
        # α² per direction, numpy order (z, y, x)
        a2s = [float(a) ** 2 for a in
               reversed(np.broadcast_to(np.asarray(alpha, dtype=float), (d,)).tolist())]
        self.walled = not grid.periodic[-1]
        n = [int(v) for v in reversed(grid.nnodes)]        # numpy order (z, y, x)
        h = [float(v) for v in reversed(grid.h)]
        self.axes = tuple(range(1 if self.walled else 0, d))  # transformed numpy axes
        self.sizes = tuple(n[ax] for ax in self.axes)
        # modal shift 1 + α² Σ 4/Δ² sin²(πk/n) over the transformed axes (rfft on the last)
        mshape = list(n)                                    # shape of the transform
        if self.axes:
            mshape[-1] = n[-1] // 2 + 1
        shift = np.ones([mshape[ax] for ax in self.axes] or [1])
        for j, ax in enumerate(self.axes):
            k = np.arange(mshape[ax])
            lam = 4.0 / h[ax] ** 2 * np.sin(np.pi * k / n[ax]) ** 2
            shp = [1] * len(self.axes)
            shp[j] = mshape[ax]
            shift = shift + a2s[ax] * lam.reshape(shp)
        if not self.walled:
            self.inv_shift = 1.0 / shift
            return
        # tridiagonal (I − α²L_z) + α²λ per mode: rows i = 0 … N, mirror rows 0 and N
        nz, r = n[0], a2s[0] / h[0] ** 2
        s = shift.ravel()
        lower = np.full(nz, -r)
        upper = np.full(nz, -r)
        lower[0], upper[-1] = 0.0, 0.0
        upper[0], lower[-1] = -2.0 * r, -2.0 * r
        w = np.empty((nz, s.size))
        cp = np.empty((nz, s.size))
        prev = np.zeros(s.size)
        for i in range(nz):
            w[i] = 1.0 / (s + 2.0 * r - lower[i] * prev)
            cp[i] = upper[i] * w[i]
            prev = cp[i]
        self.lower, self.w, self.cp = lower, w, cp
        self.nmodes = s.size
        self._share = None  # this rank's modes' factors (solve_split)

    def solve_split(self, b, split):
        """solve() for this rank's layers b (zl, …) with the modes shared out by split."""
        bh = np.ascontiguousarray(np.fft.rfftn(b, axes=self.axes))
        shape = bh.shape
        modes = split.to_modes(bh.reshape(shape[0], self.nmodes))
        if self._share is None or self._share[0] != (split.m0, split.m1):
            self._share = ((split.m0, split.m1),
                           np.ascontiguousarray(self.w[:, split.m0:split.m1]),
                           np.ascontiguousarray(self.cp[:, split.m0:split.m1]))
        _thomas(modes, self.lower, self._share[1], self._share[2])
        return np.fft.irfftn(split.to_layers(modes).reshape(shape), s=self.sizes,
                             axes=self.axes)

    def solve(self, b):
        if not self.axes:                          # 1D column: Thomas alone
            x = np.array(b, dtype=np.float64).reshape(-1, 1)
            _thomas(x, self.lower, self.w, self.cp)
            return x.reshape(b.shape)
        bh = np.fft.rfftn(b, axes=self.axes)
        if self.walled:  # (rfftn's result need not be C-contiguous: reshape could copy)
            bh = np.ascontiguousarray(bh)
            _thomas(bh.reshape(bh.shape[0], self.nmodes), self.lower, self.w, self.cp)
        else:
            bh *= self.inv_shift
        return np.fft.irfftn(bh, s=self.sizes, axes=self.axes)


class FFTHelmholtzPC:
    """petsc4py python PC context: y ← (I − α²L)⁻¹ Γ⁻¹ x, i.e. M⁻¹ x for M = Γ(I − α²L)."""

    def __init__(self, grid, alpha):
        self.solver = FFTHelmholtz(grid, alpha)
        self.split = _ModeSplit(grid, self.solver.nmodes) if mode_split_applicable(grid) \
            else None
        self.gather = None if self.split else _Gather(grid)
        self.shape = grid.owned_shape
        self.inv_gamma = 1.0 / grid.owned(grid.gamma)

    def setUp(self, pc):
        pass

    def apply(self, pc, x, y):
        b = x.getArray(readonly=True).reshape(self.shape) * self.inv_gamma
        if self.split:
            y.getArray()[...] = self.solver.solve_split(b, self.split).ravel()
            return
        sol = self.solver.solve(self.gather.all(b))
        y.getArray()[...] = self.gather.part(sol).ravel()


def fft_ksp(grid, mat, alpha, prefix):
    """KSP preonly + the FFT/Thomas PCSHELL on operator mat (options are not read: exact)."""
    ksp = PETSc.KSP().create(comm=grid.comm)
    ksp.setOptionsPrefix(prefix)
    ksp.setType(PETSc.KSP.Type.PREONLY)
    ksp.setOperators(mat)
    pc = ksp.getPC()
    pc.setType(PETSc.PC.Type.PYTHON)
    pc.setPythonContext(FFTHelmholtzPC(grid, alpha))
    ksp.setInitialGuessNonzero(False)
    ksp.setUp()
    _LIVE[id(ksp)] = ksp
    return ksp
