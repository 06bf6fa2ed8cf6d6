"""Diabatic heating (3.7): dθ_k/dt = Q(X_k, t)/π(X_k), the 'conveyor belt' of §3.2.4.

    Q(x, t) = Q0 · s(t) · [G(x − x_heat) − G(x − x_cool)],   G(r) = exp(−|r|²/(2σ²))
    s(t)    = sin²(πt/T) on [0, T]           (profile 'sin2', default)
            = exp(1 − 1/(1 − (2t/T − 1)²))   (profile 'bump', C^∞, peak 1 at T/2)
            = 0 after T.
Distances are taken periodically in periodic directions.  With targets: probes only the
massless particles are heated (the massive ones keep their θ).  With rate: theta the θ
tendency is Q itself, dθ_k/dt = Q(X_k, t), not Q/π: each θ_k is then a slow function of time
along its path, with no dependence on where in its buoyancy oscillation the particle is — the
picture of §3.2.3 in which E_os/ω (3.17) is the adiabatic invariant (docs/adiabatic_balance.md).
The same kernels run with π replaced by 1 (the midpoint heating's Gaussians are multiplied by
the extrapolated π* its kernel divides by: θ̇ = Q to round-off).
"""
import numba
import numpy as np

from ..kernels.midpoint_heat import exponents, heat_exponents, heat_update


class ConveyorBelt:
    def __init__(self, section, grid):
        self.Q0 = float(section.Q0)
        self.sigma = float(section.sigma)
        self.heat = np.asarray(section.heat_centre, float)
        self.cool = np.asarray(section.cool_centre, float)
        self.T = float(section.period)
        self.profile_name = section.profile
        self.probes_only = getattr(section, "targets", "all") == "probes"
        self.by_exner = getattr(section, "rate", "exner") == "exner"  # (3.7); else θ̇ = Q
        self.length = grid.upper - grid.lower
        self.periodic = grid.periodic.astype(bool)
        self._iperiodic = grid.periodic.astype(np.int64)
        self._G = np.zeros(0)

    def profile(self, t):
        T = self.T
        if t <= 0.0 or t >= T:
            return 0.0
        if self.profile_name == "sin2":
            return float(np.sin(np.pi * t / T) ** 2)
        u = 2.0 * t / T - 1.0
        return float(np.exp(1.0 - 1.0 / (1.0 - u * u)))

    def rate(self, X, t):
        """Q(X_k, t) at positions X (n, d) (diagnostics; the distances by heat_exponents, the
        midpoint heating's kernel, with no drift back)."""
        s = self.profile(t)
        n, d = X.shape
        if s == 0.0 or self.Q0 == 0.0:
            return np.zeros(n)
        G = np.zeros(2 * n)
        heat_exponents(X, np.zeros((n, d)), np.arange(d, dtype=np.int64), 0.0, self.heat,
                       self.cool, 1.0 / (2.0 * self.sigma ** 2), self.length, self._iperiodic, G)
        np.exp(G, out=G)
        return self.Q0 * s * (G[:n] - G[n:])

    def tendency(self, X, pi_p, t):
        """dθ_k/dt at positions X (n, d) with π* at them pi_p: Q/π* (3.7) or, with rate:
        theta, Q (diagnostics)."""
        q = self.rate(X, t)
        return q / pi_p if self.by_exner else q

    def active(self, t):
        return self.Q0 != 0.0 and self.profile(t) != 0.0

    def update(self, theta, X, pi_p, h, t, mass=None):
        """θ_k += h Q(X_k, t)/π(X_k) in place (compiled; h Q(X_k, t) with rate: theta).
        Returns −1, or the first particle with π ≤ 0 (nothing is written for it).  mass:
        needed with targets: probes; pi_p: not read with rate: theta (may be None)."""
        s = self.profile(t)
        if s == 0.0 or self.Q0 == 0.0:
            return -1
        if not self.probes_only:
            return self._update(theta, X, pi_p, h * self.Q0 * s)
        idx = np.flatnonzero(~(mass > 0))  # the massless particles alone, the same update
        th = theta[idx]
        k = self._update(th, X[idx], None if pi_p is None else pi_p[idx], h * self.Q0 * s)
        theta[idx] = th
        return int(idx[k]) if k >= 0 else -1

    def _update(self, theta, X, pi_p, amp):
        if not self.by_exner:
            pi_p = np.ones(theta.shape[0])
        return _heat(theta, X, pi_p, amp, self.heat, self.cool, 1.0 / (2.0 * self.sigma ** 2),
                     self.length, self.periodic.astype(np.int64))


    def exponents(self, X, V, vmap, h, mass=None, P=None):
        """G_k = exp(−|X_mid − x_heat|²/(2σ²)), G_{n+k} the same for x_cool, at the mid-drift
        positions X_mid = X − (h/2)V (kernels/midpoint_heat.py; numpy's vectorised exp); zero
        for the massive particles with targets: probes.  With rate: theta both are multiplied
        by P (n,), the extrapolated π* the midpoint kernels divide by (`extrapolated`).  A view
        of an internal buffer."""
        n = X.shape[0]
        if self._G.shape[0] != 2 * n:
            self._G = np.zeros(2 * n)
        if not self.by_exner and P is None:
            raise ValueError("rate: theta needs P, the extrapolated π* (extrapolated)")
        if self.probes_only:  # the massless particles alone (the same values), zero elsewhere
            idx = np.flatnonzero(~(mass > 0))
            G = np.empty(2 * idx.shape[0])
            self._fill(X[idx], V[idx], vmap, h, None if P is None else P[idx], G)
            self._G[...] = 0.0
            self._G[idx] = G[:idx.shape[0]]
            self._G[n + idx] = G[idx.shape[0]:]
            return self._G
        self._fill(X, V, vmap, h, P, self._G)
        return self._G

    def _fill(self, X, V, vmap, h, P, G):
        n = X.shape[0]
        exponents(X, V, vmap, 0.5 * h, self.heat, self.cool, 1.0 / (2.0 * self.sigma ** 2),
                  self.length, self._iperiodic, G)  # vectorised in 2D
        np.exp(G, out=G)  # numpy's vectorised exp (libm's is ~10× slower here)
        if not self.by_exner:
            G[:n] *= P
            G[n:] *= P

    @staticmethod
    def extrapolated(pi_now, pi_prev):
        """P = 1.5 π_now − 0.5 π_prev, the midpoint heating's π* at t^{n+1/2}."""
        return 1.5 * pi_now - 0.5 * pi_prev

    def amplitude(self, h, t):
        """h Q0 s(t): the factor of (G_h − G_c)/P in the midpoint update."""
        return h * self.Q0 * self.profile(t)

    def midpoint(self, theta, X, V, vmap, pi_now, pi_prev, h, t, mass=None):
        """The midpoint heating of one step (kernels/midpoint_heat.py): θ_k += h Q(X_mid, t)/P
        (h Q(X_mid, t) with rate: theta) with X_mid = X − (h/2)V, P = 1.5 π_now − 0.5 π_prev;
        π_prev ← π_now.  t is the step's
        midpoint time.  Returns −1 or the first particle with P ≤ 0.  mass: needed with
        targets: probes.  (The Störmer–Verlet step fuses the update into the deposit instead:
        `exponents` here, kernels.deposit_heated there.)"""
        P = None if self.by_exner else self.extrapolated(pi_now, pi_prev)
        G = self.exponents(X, V, vmap, h, mass, P)
        return heat_update(theta, G, pi_now, pi_prev, self.amplitude(h, t))


@numba.njit(cache=True)
def _heat(theta, X, pi_p, amp, heat, cool, inv2s2, length, periodic):
    n, d = X.shape
    for k in range(n):
        rh = 0.0
        rc = 0.0
        for a in range(d):
            dh = X[k, a] - heat[a]
            dc = X[k, a] - cool[a]
            if periodic[a]:
                dh -= length[a] * np.round(dh / length[a])
                dc -= length[a] * np.round(dc / length[a])
            rh += dh * dh
            rc += dc * dc
        p = pi_p[k]
        if not p > 0.0:
            return k
        theta[k] += amp * (np.exp(-rh * inv2s2) - np.exp(-rc * inv2s2)) / p
    return -1
