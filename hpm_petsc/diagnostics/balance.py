"""Balance diagnostics of §3.2.3, from the same gather as the force (A = −θ∇π* − g k, the
Coriolis term is not in A).

hydrostatic_residual_max  max_k |θ_k Σ π*_i ∂_Z ψ_i(X_k) + g| = max |A_z|        (3.15)
mean_u, mean_v            mass-weighted mean horizontal velocity
ageostrophic_energy       E_ag = ½ Σ m_k [(u_k − u_g,k)² + (v_k − v_g,k)²]       (§3.2.3)
balance_residual_rel      ‖u − u_g‖₂/‖u_g‖₂ over the massive particles (Leimkuhler–Reich ch. 12)
with (u_g, v_g) from (3.13)–(3.14) as the discrete scheme balances them
(stepping/rotation.py: f_eff, not f).
"""
import numpy as np
from mpi4py import MPI

from .base import Diagnostic


def _horizontal(V, vdim):
    u = V[:, 0] if vdim > 1 else np.zeros(V.shape[0])
    v = V[:, 1] if vdim == 3 else np.zeros(V.shape[0])
    return u, v


class HydrostaticBalance(Diagnostic):
    names = ("hydrostatic_residual_max", "mean_u", "mean_v")

    def compute(self, run):
        with run.particles.fields("V", "A", "mass") as (V, A, m):
            massive = m > 0
            res = float(np.max(np.abs(A[massive, -1]))) if massive.any() else 0.0
            u, v = _horizontal(V, run.particles.vdim)
            sums = np.array([np.dot(m, u), np.dot(m, v), np.sum(m)])
        res = run.mpi.allreduce(res, op=MPI.MAX)
        su, sv, sm = run.mpi.allreduce(sums)
        return dict(hydrostatic_residual_max=res, mean_u=su / sm, mean_v=sv / sm)


class GeostrophicBalance(Diagnostic):
    names = ("ageostrophic_energy", "balance_residual_rel")

    def compute(self, run):
        with run.particles.fields("X", "V", "A", "mass") as (X, V, A, m):
            massive = m > 0
            ug = run.rotation.balanced_velocity(X[massive], A[massive])
            u, v = _horizontal(V[massive], run.particles.vdim)
            du, dv = u - ug[:, 0], v - ug[:, 1]
            sums = np.array([0.5 * np.dot(m[massive], du * du + dv * dv),
                             np.dot(du, du) + np.dot(dv, dv), np.sum(ug * ug)])
        e_ag, r2, g2 = run.mpi.allreduce(sums)
        return dict(ageostrophic_energy=e_ag,
                    balance_residual_rel=float(np.sqrt(r2 / g2)) if g2 > 0 else float("nan"))

    def summary(self, run, series):
        e = series["ageostrophic_energy"]
        return dict(ageostrophic_energy_initial=float(e[0]), ageostrophic_energy_final=float(e[-1]),
                    ageostrophic_energy_max=float(np.max(e)))


def turning_frequency(t, u, v):
    """Angular frequency at which (u, v) turns clockwise (the inertial oscillation turns at
    −f): least-squares slope of the unwrapped phase of u + iv, sign flipped."""
    phase = np.unwrap(np.angle(np.asarray(u) + 1j * np.asarray(v)))
    return float(-np.polyfit(np.asarray(t), phase, 1)[0])
