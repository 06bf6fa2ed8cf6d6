"""Buoyancy (Brunt–Väisälä) frequency of a displaced particle, §3.2.3.

Frozen field:  δZ̈ = −ω² δZ with ω² = θ_k Σ_i π⁰_i ∂²_Z ψ_i(Z_k); for the column's
π⁰ = a + 1/z² and θ = −g/∂_Zπ⁰ this is ≈ 3g/z.
"""
import numpy as np

from ..kernels.bspline import second_derivative_weights
from ..physics.column import pi0_profile


def frozen_field_frequency(run, z0, theta):
    """ω from θ Σ_i π⁰_i ∂²ψ_i(z0) with the vertical spline of the run's grid (α = 0)."""
    g = run.grid
    a = g.dim - 1
    s = (z0 - g.lower[a]) * g.inv_h[a]
    d2w = np.zeros(4)
    first = second_derivative_weights(s, g.order, d2w)
    last = g.nnodes[a] - 1
    total = 0.0
    for q in range(g.order + 1):
        j = first + q
        j = -j if j < 0 else (2 * last - j if j > last else j)
        zj = g.lower[a] + j * g.h[a]
        total += pi0_profile(zj, run.case.column.pi_offset, run.case.column.z_min) * d2w[q] \
            * g.inv_h[a] ** 2
    w2 = theta * total
    return float(np.sqrt(w2)) if w2 > 0 else float("nan")


def measured_frequency(t, x):
    """Angular frequency of an oscillation about 0 from its zero crossings (least squares on
    the linearly interpolated crossing times, t_c = t_0 + n·T/2)."""
    t = np.asarray(t)
    x = np.asarray(x)
    s = np.signbit(x)
    idx = np.nonzero(s[1:] != s[:-1])[0]
    if len(idx) < 3:
        return float("nan")
    x0, x1 = x[idx], x[idx + 1]
    tc = t[idx] + (t[idx + 1] - t[idx]) * x0 / (x0 - x1)
    n = np.arange(len(tc))
    half_period = np.polyfit(n, tc, 1)[0]
    return float(np.pi / half_period)
