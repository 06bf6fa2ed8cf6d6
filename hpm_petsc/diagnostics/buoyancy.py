"""Buoyancy oscillations of massless probes, §3.2.3.

Frozen field:  δZ̈ = −ω² δZ with ω² = θ_k Σ_i π_i ∂²_Z ψ_i(X_k)  (compiled second-derivative
gather); for the column's π⁰ = a + 1/z² and θ = −g/∂_Zπ⁰ this is ≈ 3g/z.

Oscillatory energy (3.17), per probe at each step, about the probe's current equilibrium: the
height Z_eq on its vertical where θ_k ∂_Zπ*(Z_eq) = −g (Newton, a fixed 4 iterations from Z),
and the exact frozen-field energy of the probe above it,

    E_os = ½ (w − Ż_eq)² + θ_k [π*(Z) − π*(Z_eq)] + g (Z − Z_eq),   ω² = θ_k ∂²_Zπ*(Z_eq),

which is (3.17), ½[(δŻ)² + ω²δZ²] with δZ = Z − Z_eq, to O(δZ³).  Under heating the
equilibrium moves: differentiating θ ∂_Zπ*(Z_eq) = −g in time with π* held (the frozen
field), Ż_eq = (θ̇_k/θ_k) g/ω² with θ̇_k = Q(X_k, t)/π*(X_k) (3.7) (Q with heating.rate:
theta); without it the drift of the equilibrium would enter E_os as a cross term 2 w Ż_eq, of
relative size 2Ż_eq/(ω δZ).
E_os/ω is the candidate adiabatic invariant under slow heating (but see docs/
adiabatic_balance.md: with θ̇ = Q/π* the heating is stronger at the top of the orbit and the
invariant is E_os/(ω π*(Z_eq)) instead).  At finite amplitude E_os/ω is the small-amplitude
form of the action I = (1/π)∫√(2(E_os − V)) dZ over the orbit in the frozen potential, which
is computed too (turning points by Newton, Gauss–Chebyshev quadrature).  Recorded per step: z,
E_os, E_os_over_omega, w, dz = Z − Z_eq, omega, pi_eq = π*(Z_eq), action and omega_orbit
(the orbit's own frequency in the frozen field, 2π over its period).  The Newton and
the gathers run on the global probe list: each point is evaluated by the rank that owns it
and summed over ranks, so every rank holds the same values and the number of ranks does not
change them.
"""
import numpy as np

from .base import Diagnostic

NEWTON = 4
TURNING_NEWTON = 3
NODES = 16  # Gauss–Chebyshev nodes of the action integral


class Probes(Diagnostic):
    """Per-step rows probes/<name> for the names of per_step (ordered by probe index)."""

    per_step = ("z", "E_os", "E_os_over_omega", "w", "dz", "omega", "pi_eq", "action",
                "omega_orbit")

    def __init__(self, run):
        bg = run.background
        self.n = bg.n_probes
        self.first = bg.n_massive

    def _state(self, run):
        """Positions (n, d), w, θ of every probe, on every rank."""
        n, d = self.n, run.grid.dim
        buf = np.zeros((n, d + 2))
        with run.particles.fields("X", "V", "theta", "gid") as (X, V, th, gid):
            sel = gid >= self.first
            idx = (gid[sel] - self.first).astype(int)
            buf[idx, :d] = X[sel]
            buf[idx, d] = V[sel, -1]
            buf[idx, d + 1] = th[sel]
        if run.mpi.size > 1:
            buf = run.mpi.allreduce(buf)
        return buf[:, :d], buf[:, d], buf[:, d + 1]

    def _at(self, run, kinds, local, P):
        """{kind: Σ_i π_i K_i(P)} for kinds among value, gradient (∂_Z), second (∂²_Z), at the
        global points P: each point by the rank that owns it, summed over ranks (collective;
        local: this rank's ghosted π* array, taken once per row)."""
        mine = run.particles.owners(P) == run.particles.rank
        Pm = np.ascontiguousarray(P[mine])
        kern, args = run.model.kernels, run.grid.kernel_args()
        out = np.zeros((len(kinds), P.shape[0]))
        for j, kind in enumerate(kinds):
            if kind == "gradient":
                val = np.zeros(Pm.shape)
                bad = kern.gradient(Pm, local, *args, val)
                val = val[:, -1]
            else:
                val = np.zeros(Pm.shape[0])
                fn = kern.interpolate if kind == "value" else kern.second_z
                bad = fn(Pm, local, *args, val)
            if bad >= 0:  # cannot happen: P is clipped to the grid and each point is owned
                raise RuntimeError(f"probe diagnostic: point {Pm[bad]} outside this rank's grid")
            out[j, mine] = val
        if run.mpi.size > 1:
            out = run.mpi.allreduce(out)
        return out

    def row(self, run, t=0.0):
        """Collective: arrays (n_probes,) for each per-step name at time t."""
        X, w, th = self._state(run)
        g = run.case.physics.g
        pi = run.grid.to_local(run.model.pi_star).getArray(readonly=True).copy()  # collective
        lo, hi = float(run.grid.lower[-1]), float(run.grid.upper[-1])
        margin = 1e-9 * (hi - lo)
        P = X.copy()
        with np.errstate(divide="ignore", invalid="ignore"):
            for _ in range(NEWTON):  # the same count on every rank
                dz, d2 = self._at(run, ("gradient", "second"), pi, P)
                step = np.where(d2 > 0, (th * dz + g) / (th * d2), 0.0)
                P[:, -1] = np.clip(P[:, -1] - np.nan_to_num(step), lo + margin, hi - margin)
            d2, veq = self._at(run, ("second", "value"), pi, P)
            vz, = self._at(run, ("value",), pi, X)
            w2 = th * d2
            zdot = 0.0
            if run.heating is not None:
                zdot = run.heating.tendency(X, vz, t) / th * g / w2
            eos = 0.5 * (w - zdot) ** 2 + th * (vz - veq) + g * (X[:, -1] - P[:, -1])
            omega = np.where(w2 > 0, np.sqrt(w2), np.nan)
            action, orbit = self._action(run, pi, P, th, veq, eos, omega, lo + margin,
                                         hi - margin)
            return dict(z=X[:, -1].copy(), E_os=eos, E_os_over_omega=eos / omega, w=w,
                        dz=X[:, -1] - P[:, -1], omega=omega, pi_eq=veq, action=action,
                        omega_orbit=orbit)

    def _action(self, run, pi, P, th, veq, E, omega, lo, hi):
        """The action I = (1/π) ∫ √(2(E − V(Z))) dZ between the turning points of the frozen
        potential V(Z) = θ[π*(Z) − π*(Z_eq)] + g(Z − Z_eq) (E/ω for a harmonic oscillator),
        and the orbit's angular frequency ω_orbit = π / ∫ dZ/√(2(E − V)) (collective).
        Turning points by Newton on V = E from Z_eq ± √(2E)/ω; with Z = c + h cos φ both
        integrals are smooth in φ on [0, π]: I by Gauss–Chebyshev of the 2nd kind, the half
        period by the midpoint rule (Gauss–Chebyshev of the 1st kind).  I is the exact
        adiabatic invariant of a probe whose θ changes slowly, at any amplitude, where E_os/ω
        is its small-amplitude form; ω_orbit is the frequency the orbit has, the field's
        curvature averaged over ±a where ω is its value at Z_eq."""
        n = self.n
        g = run.case.physics.g
        zeq = P[:, -1]
        ok = (E > 0) & np.isfinite(omega)
        amp = np.where(ok, np.sqrt(2.0 * np.maximum(E, 0.0)) / np.where(ok, omega, 1.0), 0.0)
        Q = np.vstack([P, P])
        Q[:n, -1] = np.clip(zeq - amp, lo, hi)
        Q[n:, -1] = np.clip(zeq + amp, lo, hi)
        th2, veq2, E2 = np.tile(th, 2), np.tile(veq, 2), np.tile(E, 2)
        for _ in range(TURNING_NEWTON):  # the same count on every rank
            val, grad = self._at(run, ("value", "gradient"), pi, Q)
            v = th2 * (val - veq2) + g * (Q[:, -1] - np.tile(zeq, 2))
            dv = th2 * grad + g
            step = np.where(np.abs(dv) > 0, (v - E2) / dv, 0.0)
            Q[:, -1] = np.clip(Q[:, -1] - np.nan_to_num(step), lo, hi)
        zm, zp = Q[:n, -1], Q[n:, -1]
        c, h = 0.5 * (zp + zm), 0.5 * (zp - zm)
        ang = orbit_angles()
        m = len(ang)
        R = np.repeat(P, m, axis=0)
        R[:, -1] = np.clip((c[:, None] + h[:, None] * np.cos(ang)[None, :]).ravel(), lo, hi)
        vr = (np.repeat(th, m) * (self._at(run, ("value",), pi, R)[0] - np.repeat(veq, m))
              + g * (R[:, -1] - np.repeat(zeq, m))).reshape(n, m)
        action, orbit = orbit_integrals(h, 2.0 * (E[:, None] - vr))
        return np.where(ok, action, 0.0), np.where(ok, orbit, np.nan)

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


def orbit_angles(nodes=NODES):
    """The φ of Z = c + h cos φ at which 2(E − V) is taken for orbit_integrals: the action's
    Gauss–Chebyshev (2nd kind) nodes kπ/(nodes + 1), then the half period's midpoint nodes
    (k − ½)π/nodes, k = 1 … nodes."""
    k = np.arange(1, nodes + 1)
    return np.concatenate([k * np.pi / (nodes + 1), (k - 0.5) * np.pi / nodes])


def orbit_integrals(h, kin, nodes=NODES):
    """(I, ω_orbit) per orbit (rows) from kin = 2(E − V) at orbit_angles(nodes), h the half
    width of [Z−, Z+]: I = (1/π)∫√(2(E − V)) dZ and ω_orbit = π/∫dZ/√(2(E − V)).  ω_orbit is
    NaN where 2(E − V) ≤ 0 at a period node (a failed turning point).  Shared by the grid's
    probes (Probes._action) and the gridless one (studies/eos.py continuum_probe)."""
    sin = np.sin(orbit_angles(nodes))
    action = h / (nodes + 1) * (np.sqrt(np.maximum(kin[:, :nodes], 0.0)) * sin[:nodes]).sum(axis=1)
    good = np.all(kin[:, nodes:] > 0, axis=1)
    half = np.pi / nodes * h * (sin[nodes:] / np.sqrt(np.where(good[:, None], kin[:, nodes:],
                                                              1.0))).sum(axis=1)
    return action, np.where(good & (half > 0), np.pi / np.where(half > 0, half, 1.0), np.nan)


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
