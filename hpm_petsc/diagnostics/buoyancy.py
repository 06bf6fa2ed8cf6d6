"""Buoyancy oscillations of massless probes, §3.2.3.

Frozen field:  δZ̈ = −ω² δZ with ω² = θ_k Σ_i π_i ∂²_Z ψ_i(X_k)  (compiled second-derivative
gather); for the column's π⁰ = a + 1/z² and θ = −g/∂_Zπ⁰ this is ≈ 3g/z.
Oscillatory energy (3.17), per probe at each step, with the displacement from the current
equilibrium taken from the same gather (one Newton step of θ ∂_Zπ*(Z) = −g):
    δZ = −A_z/ω²,  E_os = ½[(δŻ)² + ω² δZ²] = ½[w² + A_z²/ω²],
and E_os/ω, the candidate adiabatic invariant under slow heating.
"""
import numpy as np

from .base import Diagnostic


class Probes(Diagnostic):
    """Per-step rows probes/z, probes/E_os, probes/E_os_over_omega (ordered by probe index)."""

    per_step = ("z", "E_os", "E_os_over_omega")

    def __init__(self, run):
        bg = run.background
        self.n = bg.n_probes
        self.first = bg.n_massive

    def row(self, run):
        """Collective: arrays (n_probes,) for each per-step name."""
        n = self.n
        out = np.zeros((3, n))
        with run.particles.fields("X", "gid") as (X, gid):
            sel = gid >= self.first
            Xp = X[sel].copy()
            idx = (gid[sel] - self.first).astype(int)
        d2 = run.model.second_z(run.model.pi_star, Xp)  # collective (ghost update)
        with run.particles.fields("V", "A", "theta", "gid") as (V, A, th, gid):
            sel = gid >= self.first
            w2 = th[sel] * d2
            w, az = V[sel, -1], A[sel, -1]
            with np.errstate(divide="ignore", invalid="ignore"):
                eos = 0.5 * (w * w + az * az / w2)
                out[1, idx] = eos
                out[2, idx] = eos / np.sqrt(w2)
            out[0, idx] = Xp[:, -1]
        if run.mpi.size > 1:
            out = run.mpi.allreduce(out)
        return dict(zip(self.per_step, out))

    def summary(self, run, probe_series):
        """Measured frequency of each probe next to the frozen-field prediction."""
        bg = run.background
        P = bg.probe_equilibrium
        mine = run.particles.owners(P) == run.particles.rank
        pred = np.zeros(self.n)
        pred[mine] = bg.probe_theta[mine] * run.model.second_z(bg.pi0, P[mine])
        pred = run.mpi.allreduce(pred)
        t, z = probe_series["time"], probe_series["z"]
        out = []
        for i in range(self.n):
            z0 = float(P[i, -1])
            out.append(dict(z0=z0, omega_measured=measured_frequency(t, z[:, i] - z0),
                            omega_frozen_field=float(np.sqrt(pred[i])) if pred[i] > 0
                            else float("nan"),
                            omega_analytic=float(np.sqrt(3.0 * run.case.physics.g / z0))))
        return out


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
