"""Coriolis −f k×v of (3.4)/(3.9) inside Störmer–Verlet: which drift, and the balance it holds.

f-plane (constant f; 2.5D slice, or 3D periodic in y) — Scovel's splitting
    kick(Δt/2) ∘ G(Δt) ∘ kick(Δt/2),  G the exact flow of Ẋ = v, v̇ = −f k×v:
    V ← V e^{−ifΔt},  Z ← Z + V (1 − e^{−ifΔt})/(if)   (V = u + iv, Z = x + iy),  z += Δt w.
    Explicit, symmetric, symplectic for the magnetic two-form
    ω = Σ m (dv∧dX + f dx∧dy) (the two-form printed in §3.2.2 has the opposite sign on the f
    term; tests/test_push_kernels.py checks that this one is preserved and that one is not),
    exact inertial frequency f.  In the 2.5D slice y is
    not a position; M_k = v_k + f x_k (x unwrapped) is conserved per particle.
β-plane f = f0 + β(y − y0) (3D, walls in y; also the f-plane with walls in y): with
    F(y) = ∫f, p_x = u − F(y), the drift splits into explicit exact flows X(Δt/2) Y(Δt) X(Δt/2)
    Z(Δt) — X: x += τu, v −= τ f(y) u;  Y: y += τv, u += F(y_new) − F(y_old) — which is
    symplectic for ω with f(y) (He, Zhou, Sun, Liu & Qin 2017); inertial frequency
    (2/Δt) asin(fΔt/2).
Coriolis does no work, so the modified energy stays conserved to O(Δt²) without drift.

Discrete balance.  A force a (the gather, Coriolis excluded) is held still by the velocity
that is a fixed point of kick/drift/kick, V* = B a, not by the continuous u_g = a_y/f,
v_g = −a_x/f.  For Scovel B = (1/f_eff)[[0, 1], [−1, 0]], f_eff = (2/Δt) tan(fΔt/2); for the
split drift B = (I − M)⁻¹ (Δt/2)(I + M) = [[0, 1/f], [−(1 − (fΔt/2)²)/f, 0]], M its velocity
map at the local f (exact for f-plane, to O(βΔt) on the β-plane).  Balance
diagnostics and balanced initial states use B (a state built with 1/f oscillates at
O((fΔt)²), and an E_ag measured with it shows a false floor rising with f).
"""
import numpy as np

from ..kernels import push


class Rotation:
    def __init__(self, section, grid, dt):
        self.f0 = float(section.f0)
        self.beta = float(section.beta)
        self.dt = float(dt)
        self.dim = grid.dim
        lo, hi = grid.lower, grid.upper
        self.y0 = float(section.y0) if section.y0 is not None else \
            (0.5 * (lo[1] + hi[1]) if grid.dim == 3 else 0.0)
        # exact gyration unless y is a walled position direction or f varies
        self.split = self.beta != 0.0 or (grid.dim == 3 and not grid.periodic[1])

    def f_at(self, X):
        """f at the positions X (n, d)."""
        if self.beta == 0.0 or self.dim < 3:
            return np.full(X.shape[0], self.f0)
        return self.f0 + self.beta * (X[:, 1] - self.y0)

    def drift(self, X, V, lo, hi, periodic, vmap):
        if self.split:
            return push.beta_drift(X, V, self.dt, self.f0, self.beta, self.y0, lo, hi, periodic)
        return push.gyrate_drift(X, V, self.dt, self.f0, lo, hi, periodic, vmap)

    def balanced_velocity(self, X, A):
        """(u_g, v_g) (n, 2) that the discrete scheme holds still against the gather A (n, d):
        u_g = c_u a_y, v_g = −c_v a_x (see the module docstring; B is anti-diagonal)."""
        f = self.f_at(X)
        h = self.dt
        if self.split:  # (I − M)⁻¹ (Δt/2)(I + M), a = fΔt/2: [[0, 1/f], [−(1 − a²)/f, 0]]
            cu = np.divide(1.0, f, out=np.zeros_like(f), where=f != 0.0)
            cv = (1.0 - (0.5 * f * h) ** 2) * cu
        else:           # Scovel: 1/f_eff, f_eff = (2/Δt) tan(fΔt/2)
            f_eff = (2.0 / h) * np.tan(0.5 * f * h)
            cu = cv = np.divide(1.0, f_eff, out=np.zeros_like(f), where=f_eff != 0.0)
        ug = np.zeros((X.shape[0], 2))
        if self.dim == 3:
            ug[:, 0] = cu * A[:, 1]
        ug[:, 1] = -cv * A[:, 0]
        return ug


def make_rotation(case, grid):
    """The case's Rotation, or None when f = 0 (no Coriolis step at all)."""
    return Rotation(case.rotation, grid, case.time.dt) if case.rotation.on else None
