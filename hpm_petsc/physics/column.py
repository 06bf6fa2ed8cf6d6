"""The hydrostatic column of §3.2.4, in d = 1, 2, 3 (homogeneous in the horizontal).

    grid values   π⁰_i = a + 1/z_i²                       (a = column.pi_offset, paper: 10;
                  z_i below column.z_min use z_min: a grid down to z = 0 stays finite)
    particles     Z_k(0) = z_start + k·s·Δz, k = 1, 2, … below z_end (paper: z_start = 1/2, s = 1/4)
    θ_k           from hydrostatic balance θ_k ∂_Z π⁰(Z_k) = −g,  π⁰(z) = Σ_i ψ_i(z) π⁰_i
    m_k           = ρ0T0 µ⁰(Z_k) V_k / θ_k,  µ⁰ = (π⁰/c_p)^{c_v/R}, V_k the particle volume —
                  so that µ_i ≈ µ⁰(z_i), i.e. π(µ_i) ≈ π⁰_i
and the force uses π_i(t) + π⁰_i − π_i(0) (HPMModel.set_balance_correction), which balances
the discrete system exactly at t = 0.  Horizontally the particles sit on a lattice of
`per_cell` points per cell per direction.
"""
import numpy as np


def pi0_profile(z, pi_offset, z_min=0.0):
    """π⁰(z) = a + 1/max(z, z_min)²  (z_min keeps grid values finite below the particles)."""
    z = np.maximum(z, z_min)
    return pi_offset + 1.0 / (z * z)


def lattice(case, grid):
    """Unperturbed positions (n, d) of the massive particles and the particle volume."""
    c = case.column
    dz = grid.h[-1]
    top = grid.upper[-1]
    step = c.spacing * dz
    kmax = int(np.floor((top - c.z_start) / step))
    z = c.z_start + step * np.arange(1, kmax + 1)
    z = z[z < (c.z_end if c.z_end is not None else top)]
    axes = []
    volume = step
    for a in range(grid.dim - 1):
        n = grid.cells[a] * c.per_cell
        axes.append(grid.lower[a] + (np.arange(n) + 0.5) * (grid.h[a] / c.per_cell))
        volume *= grid.h[a] / c.per_cell
    axes.append(z)
    mesh = np.meshgrid(*axes, indexing="ij")
    X = np.stack([m.ravel() for m in mesh], axis=1)
    return X, volume


def probe_positions(case, grid):
    """Equilibrium positions (n, d) and initial displacements (n,) of the massless probes."""
    d = grid.dim
    X = np.zeros((len(case.probes), d))
    dz = np.zeros(len(case.probes))
    for n, p in enumerate(case.probes):
        if d > 1:
            X[n, :-1] = p.x if p.x else 0.5 * (grid.lower[:-1] + grid.upper[:-1])
        X[n, -1] = p.z
        dz[n] = p.dz
    return X, dz


def pi0_field(case, grid):
    """Global Vec of π⁰_i on the grid nodes."""
    vec = grid.global_vec()
    z = grid.owned_mesh()[-1]
    grid.owned(vec)[...] = np.broadcast_to(
        pi0_profile(z, case.column.pi_offset, case.column.z_min), grid.owned_shape)
    return vec


def balanced_theta(model, pi0, X, g):
    """θ_k = −g / ∂_Z π⁰(X_k), the hydrostatic balance of §3.2.4 (X: this rank's particles)."""
    dpi = model.frozen_field_gradient(pi0, X)[:, -1]
    return -g / dpi


def deposit_weights(case, model, X, volume):
    """m_k θ_k = ρ0T0 µ⁰(Z_k) V_k, so that µ_i ≈ µ⁰(z_i) and π(µ_i) ≈ π⁰_i."""
    mu0 = model.thermo.density_from_exner(pi0_profile(X[:, -1], case.column.pi_offset))
    return model.thermo.rho0T0 * mu0 * volume


def perturbation(case, X, z_lo, z_hi, grid):
    """Smooth vertical field A sin(mπ (Z − z_lo)/(z_hi − z_lo)) · cos(2π kx x/L_x)."""
    p = case.perturbation
    f = p.amplitude * np.sin(p.mode * np.pi * (X[:, -1] - z_lo) / (z_hi - z_lo))
    if p.kx and grid.dim > 1:
        Lx = grid.upper[0] - grid.lower[0]
        f = f * np.cos(2.0 * np.pi * p.kx * (X[:, 0] - grid.lower[0]) / Lx)
    return f
