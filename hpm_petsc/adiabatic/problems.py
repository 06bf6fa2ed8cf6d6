"""Right-hand sides, energies and adiabatic invariants of the §2 model problems.

All problems are written as  q'' = f(q, t)  (unit mass, p = q'), i.e. as the
(possibly time-dependent) separable Hamiltonian  H = |p|^2/2 + U(q, t).
One jitted ``force`` and one jitted ``diagnostics`` function switch on an integer
problem code, so every integrator kernel is compiled exactly once.

Parameter vector ``par`` (float64) per problem
-----------------------------------------------
VARYING_OSCILLATOR (q = [y]):
    par = [eps, omega_kind, a, b]           omega(t) from :func:`omega_fn`
SLOW_FAST (q = [x, y, x_red]):
    par = [eps, k_kind, k_a, v_k, v_q, v_g, j0]
    K(x) from :func:`k_fn`, V(x, y) = v_k x^2/2 + v_q x^4/4 + v_g x y.
    The third coordinate integrates the reduced Rubin–Ungar equation (2.8)
    x_r'' = -V_x(x_r, 0) - (j0/2) d sqrt(K(x_r))/dx  alongside (it is decoupled,
    so the joint Hamiltonian is still separable).
TWO_OSCILLATORS (q = [y1, y2]):
    par = [eps]                             §2.5, exactly as printed in the paper.

Diagnostics (NDIAG = 4 entries)
-------------------------------
VARYING_OSCILLATOR: [J, H, y, 0]
SLOW_FAST:          [J (2.6), E_red (2.7), x - x_red, E]
TWO_OSCILLATORS:    [E, J, J1, J2]
"""
import math

import numpy as np
from numba import njit

VARYING_OSCILLATOR = 0
SLOW_FAST = 1
TWO_OSCILLATORS = 2
NDIAG = 4

PROBLEM_CODES = {"varying_oscillator": VARYING_OSCILLATOR, "slow_fast": SLOW_FAST,
                 "two_oscillators": TWO_OSCILLATORS}
NDOF = {VARYING_OSCILLATOR: 1, SLOW_FAST: 3, TWO_OSCILLATORS: 2}
NPAR = {VARYING_OSCILLATOR: 4, SLOW_FAST: 7, TWO_OSCILLATORS: 1}   # minimum len(par)
DIAG_NAMES = {VARYING_OSCILLATOR: ("J", "H", "y", "unused"),
              SLOW_FAST: ("J", "E_red", "x_minus_xred", "E"),
              TWO_OSCILLATORS: ("E", "J", "J1", "J2")}

# omega(t) for the varying oscillator: name -> code  (a, b are the two parameters)
OMEGA_KINDS = {"sin": 0,      # 1 + a sin(b t)
               "tanh": 1,     # 1 + a tanh(b t)
               "linear": 2,   # 1 + a t
               "gauss": 3}    # 1 + a exp(-b t^2)
# K(x) for the slow-fast system: name -> code  (a is the parameter)
K_KINDS = {"quadratic": 0,    # 1 + a x^2
           "exp": 1,          # exp(a x)
           "cosh": 2}         # cosh(a x)


@njit(cache=True)
def omega_fn(kind, a, b, t):
    k = int(kind)
    if k == 0:
        return 1.0 + a * math.sin(b * t)
    elif k == 1:
        return 1.0 + a * math.tanh(b * t)
    elif k == 2:
        return 1.0 + a * t
    return 1.0 + a * math.exp(-b * t * t)


@njit(cache=True)
def k_fn(kind, a, x):
    """Return K(x) and K'(x)."""
    k = int(kind)
    if k == 0:
        return 1.0 + a * x * x, 2.0 * a * x
    elif k == 1:
        e = math.exp(a * x)
        return e, a * e
    return math.cosh(a * x), a * math.sinh(a * x)


@njit(cache=True)
def two_osc_omega2(t):
    """omega_1(t)^2, omega_2(t)^2 of §2.5: 1 + (-1)^i (0.5 - tanh t^2)."""
    th = math.tanh(t * t)
    return 0.5 + th, 1.5 - th


@njit(cache=True)
def force(prob, q, t, par, f):
    """f = q'' = -dU/dq at time t (writes f[:ndof])."""
    eps = par[0]
    ie2 = 1.0 / (eps * eps)
    if prob == 0:
        w = omega_fn(par[1], par[2], par[3], t)
        f[0] = -ie2 * w * w * q[0]
    elif prob == 1:
        x = q[0]
        y = q[1]
        xr = q[2]
        kk, dk = k_fn(par[1], par[2], x)
        vk = par[3]
        vq = par[4]
        vg = par[5]
        f[0] = -0.5 * ie2 * y * y * dk - (vk * x + vq * x * x * x + vg * y)
        f[1] = -ie2 * kk * y - vg * x
        kr, dkr = k_fn(par[1], par[2], xr)
        # d sqrt(K)/dx = K' / (2 sqrt K)
        f[2] = -(vk * xr + vq * xr * xr * xr) - 0.25 * par[6] * dkr / math.sqrt(kr)
    else:
        w1s, w2s = two_osc_omega2(t)
        g = math.exp(-0.5 * t * t)
        d = q[1] - q[0]          # y2 - y1
        c = g * (d + d * d * d)
        # y1'' = -w1^2/eps^2 y1 - e^{-t^2/2}[(y2-y1) + (y2-y1)^3]
        # y2'' = -w2^2/eps^2 y2 - e^{-t^2/2}[(y1-y2) + (y1-y2)^3]
        f[0] = -ie2 * w1s * q[0] - c
        f[1] = -ie2 * w2s * q[1] + c


@njit(cache=True)
def diagnostics(prob, q, p, t, par, d):
    eps = par[0]
    ie2 = 1.0 / (eps * eps)
    if prob == 0:
        w = omega_fn(par[1], par[2], par[3], t)
        e2 = p[0] * p[0] + ie2 * w * w * q[0] * q[0]
        d[0] = e2 / w
        d[1] = 0.5 * e2
        d[2] = q[0]
        d[3] = 0.0
    elif prob == 1:
        x = q[0]
        y = q[1]
        kk, dk = k_fn(par[1], par[2], x)
        sk = math.sqrt(kk)
        vk = par[3]
        vq = par[4]
        vg = par[5]
        v0 = 0.5 * vk * x * x + 0.25 * vq * x * x * x * x
        d[0] = (p[1] * p[1] + ie2 * kk * y * y) / sk
        d[1] = 0.5 * p[0] * p[0] + v0 + 0.5 * par[6] * sk
        d[2] = x - q[2]
        d[3] = 0.5 * (p[0] * p[0] + p[1] * p[1] + ie2 * kk * y * y) + v0 + vg * x * y
    else:
        w1s, w2s = two_osc_omega2(t)
        g = math.exp(-0.5 * t * t)
        e1 = p[0] * p[0] + ie2 * w1s * q[0] * q[0]
        e2 = p[1] * p[1] + ie2 * w2s * q[1] * q[1]
        dd = q[1] - q[0]
        j1 = e1 / math.sqrt(w1s)
        j2 = e2 / math.sqrt(w2s)
        d[0] = 0.5 * (e1 + e2) - 0.25 * g * (2.0 * dd * dd + dd * dd * dd * dd)
        d[1] = j1 + j2
        d[2] = j1
        d[3] = j2


# ---------------------------------------------------------------------------
# Python-side helpers (parameter vectors and initial data)
# ---------------------------------------------------------------------------

def vo_params(eps, omega="sin", a=0.5, b=1.0):
    return np.array([eps, OMEGA_KINDS[omega], a, b], dtype=np.float64)


def vo_omega(t, omega="sin", a=0.5, b=1.0):
    """Vectorised omega(t) (numpy) for validation / plotting."""
    t = np.asarray(t, dtype=float)
    if omega == "sin":
        return 1.0 + a * np.sin(b * t)
    if omega == "tanh":
        return 1.0 + a * np.tanh(b * t)
    if omega == "linear":
        return 1.0 + a * t
    return 1.0 + a * np.exp(-b * t * t)


def k_numpy(x, kind="quadratic", a=1.0):
    x = np.asarray(x, dtype=float)
    if kind == "quadratic":
        return 1.0 + a * x * x
    if kind == "exp":
        return np.exp(a * x)
    return np.cosh(a * x)


def sf_params(eps, k="quadratic", k_a=1.0, v_k=1.0, v_q=0.0, v_g=0.0, j0=1.0):
    return np.array([eps, K_KINDS[k], k_a, v_k, v_q, v_g, j0], dtype=np.float64)


def sf_initial(x0, v0, j0, k="quadratic", k_a=1.0, eps=1.0, phase=0.0):
    """Fast variables on the circle J(0) = j0 at angle `phase`:
    y(0) = eps sqrt(j0 / sqrt K) sin(phase), y'(0) = sqrt(j0 sqrt K) cos(phase),
    so J(0) = j0 for every eps (phase = 0: y(0) = 0, y'(0) = O(1))."""
    kk = float(k_numpy(x0, k, k_a))
    sk = math.sqrt(kk)
    y = eps * math.sqrt(j0 / sk) * math.sin(phase)
    vy = math.sqrt(j0 * sk) * math.cos(phase)
    q0 = np.array([x0, y, x0])
    p0 = np.array([v0, vy, v0])
    return q0, p0


def to_params(eps):
    return np.array([eps], dtype=np.float64)


def to_initial():
    """y1 = y2 = 0, y1' = y2' = 1 (at t0 = -10 in the paper)."""
    return np.zeros(2), np.ones(2)


TWO_OSC_OMEGA_MAX = math.sqrt(1.5)
