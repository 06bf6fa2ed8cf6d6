"""Centred cardinal B-splines ψ_i(x) = B_p((x − x_i)/Δ) of order p ∈ {1, 2, 3} (paper §3.2.2).

`stencil` gives, for one coordinate, the first node touched and the (at most 4) weights and
derivative weights, so that ψ_{first+q}(x) = w[q] and ∂_x ψ_{first+q}(x) = dw[q] / Δ.
These basis functions are positive and form a partition of unity, as (3.8) requires.
"""
import numba
import numpy as np

MAX_SUPPORT = 4  # nodes touched per direction by the cubic spline
SIXTH = 1.0 / 6.0  # the cubic weights multiply by this instead of dividing by 6


@numba.njit(inline="always", cache=True)
def stencil(s, order, w, dw):
    """Fill w, dw (length ≥ 4) for the grid coordinate s = (x − x_0)/Δ; return the first node.

    order 1: hat function on nodes j, j+1          (j = floor s)
    order 2: quadratic on nodes n−1, n, n+1         (n = nearest node)
    order 3: cubic on nodes j−1 … j+2
    """
    if order == 3:
        j = np.floor(s)
        t = s - j
        omt = 1.0 - t
        t2 = t * t
        t3 = t2 * t
        w[0] = omt * omt * omt * SIXTH
        w[1] = (3.0 * t3 - 6.0 * t2 + 4.0) * SIXTH
        w[2] = (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) * SIXTH
        w[3] = t3 * SIXTH
        dw[0] = -0.5 * omt * omt
        dw[1] = 1.5 * t2 - 2.0 * t
        dw[2] = -1.5 * t2 + t + 0.5
        dw[3] = 0.5 * t2
        return int(j) - 1
    elif order == 2:
        n = np.floor(s + 0.5)
        u = s - n
        a = 0.5 - u
        b = 0.5 + u
        w[0] = 0.5 * a * a
        w[1] = 0.75 - u * u
        w[2] = 0.5 * b * b
        w[3] = 0.0
        dw[0] = -a
        dw[1] = -2.0 * u
        dw[2] = b
        dw[3] = 0.0
        return int(n) - 1
    else:
        j = np.floor(s)
        t = s - j
        w[0] = 1.0 - t
        w[1] = t
        w[2] = 0.0
        w[3] = 0.0
        dw[0] = -1.0
        dw[1] = 1.0
        dw[2] = 0.0
        dw[3] = 0.0
        return int(j)


@numba.njit(inline="always", cache=True)
def second_derivative_weights(s, order, d2w):
    """∂²ψ weights (times Δ²) for orders 3, 2 (zero for order 1, whose second derivative is
    a sum of Dirac masses at the nodes); same first node as `stencil`.  Used by the
    buoyancy-frequency diagnostic, §3.2.3."""
    j = np.floor(s)
    t = s - j
    if order == 3:
        d2w[0] = 1.0 - t
        d2w[1] = 3.0 * t - 2.0
        d2w[2] = 1.0 - 3.0 * t
        d2w[3] = t
        return int(j) - 1
    elif order == 2:
        n = np.floor(s + 0.5)
        d2w[0] = 1.0
        d2w[1] = -2.0
        d2w[2] = 1.0
        d2w[3] = 0.0
        return int(n) - 1
    d2w[0] = 0.0
    d2w[1] = 0.0
    d2w[2] = 0.0
    d2w[3] = 0.0
    return int(j)


@numba.njit(inline="always", cache=True)
def cubic_weights(t):
    """The 4 cubic weights of `stencil` (order 3) for t = s − floor s, as a tuple."""
    omt = 1.0 - t
    t2 = t * t
    t3 = t2 * t
    return (omt * omt * omt * SIXTH, (3.0 * t3 - 6.0 * t2 + 4.0) * SIXTH,
            (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) * SIXTH, t3 * SIXTH)


@numba.njit(inline="always", cache=True)
def cubic_dweights(t):
    """The 4 cubic derivative weights (times Δ) of `stencil` (order 3), as a tuple."""
    omt = 1.0 - t
    t2 = t * t
    return (-0.5 * omt * omt, 1.5 * t2 - 2.0 * t, -1.5 * t2 + t + 0.5, 0.5 * t2)
