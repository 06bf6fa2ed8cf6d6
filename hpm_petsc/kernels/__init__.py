"""Compiled (numba) particle–mesh kernels.  No PETSc in here: plain arrays in, plain arrays out.

Every kernel checks the indices it touches against the array it was given and reports a
bad particle through its return value instead of writing outside the array.

`kernel_set(dim, order)` picks one set of kernels per (dimension, order), all with one
signature per role (geometry arguments `lo, inv_h, order, nnodes, periodic, gs, gm`, see
particle_mesh.py):

    deposit(X, q, lo, inv_h, order, nnodes, periodic, gs, gm, out)            out += Σ q ψ
    accelerations(X, field, theta, g, lo, inv_h, order, nnodes, periodic, gs, gm, A)
                                                             A = −θ Σ field ∇ψ − g e_z
    accelerations_value(..., A, val)        the same, and val = Σ field ψ (same weights)
    deposit_heated(X, m, θ, scale, G, π_now, π_prev, amp, <geometry>, out, q)
                                the midpoint heating's θ update, then out += Σ mθ·scale ψ
    interpolate(X, field, lo, inv_h, order, nnodes, periodic, gs, gm, val)    Σ field ψ
    gradient(X, field, lo, inv_h, order, nnodes, periodic, gs, gm, grad)      Σ field ∇ψ
    second_z(X, field, lo, inv_h, order, nnodes, periodic, gs, gm, val)       Σ field ∂²_Z ψ

each returning −1 or the index of the first particle it could not handle (nothing written
for it).  `runs`, where not None, makes the buffers a force evaluation passes as `runs=` to
its deposit_heated and then to its accelerations_value at the same positions: the particles'
runs by cell are found once (cubic2d.cell_runs in the 2D deposit) and serve both; the 3D
deposit ignores them and the 3D gather finds its own (cubic3d.cell_runs3).  Cubic splines in
1D, 2D and 3D get the unrolled fast paths (cubic1d, cubic2d, cubic3d); the 2D cubic set has a
fused deposit_heated, the others compose it (midpoint_heat).
"""
from collections import namedtuple

from . import cubic1d, cubic2d, cubic3d, particle_mesh
from .midpoint_heat import composed_deposit_heated

KernelSet = namedtuple("KernelSet", "deposit accelerations interpolate gradient second_z "
                                    "accelerations_value deposit_heated runs", defaults=(None,))

GENERIC = KernelSet(particle_mesh.deposit, particle_mesh.accelerations,
                    particle_mesh.interpolate, particle_mesh.gather_gradient,
                    particle_mesh.second_z, particle_mesh.accelerations_value,
                    composed_deposit_heated(particle_mesh.deposit))

_FAST = {
    (1, 3): KernelSet(cubic1d.deposit, cubic1d.accelerations, cubic1d.interpolate,
                      particle_mesh.gather_gradient, particle_mesh.second_z,
                      cubic1d.accelerations_value, composed_deposit_heated(cubic1d.deposit)),
    (2, 3): KernelSet(cubic2d.deposit, cubic2d.accelerations, cubic2d.interpolate,
                      particle_mesh.gather_gradient, particle_mesh.second_z,
                      cubic2d.gather, cubic2d.deposit_mass_theta, cubic2d.CellRuns),
    (3, 3): KernelSet(cubic3d.deposit, cubic3d.accelerations, cubic3d.interpolate,
                      particle_mesh.gather_gradient, particle_mesh.second_z,
                      cubic3d.gather, composed_deposit_heated(cubic3d.deposit),
                      cubic3d.CellRuns3),
}


def kernel_set(dim, order):
    """The kernels for B-splines of `order` (1, 2, 3) in `dim` (1, 2, 3) dimensions."""
    dim, order = int(dim), int(order)
    if dim not in (1, 2, 3) or order not in (1, 2, 3):
        raise ValueError(f"no particle-mesh kernels for dim={dim}, order={order}")
    return _FAST.get((dim, order), GENERIC)


def generic_kernel_set(dim, order):
    """The generic (non-unrolled) kernels, e.g. as a reference for the fast ones."""
    kernel_set(dim, order)  # validates
    return GENERIC
