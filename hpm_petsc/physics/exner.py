"""Thermodynamics of §3.2.1–3.2.2 in the density µ = ρθ/(ρ0T0).

Exner's function      π(µ) = c_p µ^{R/c_v}                          (after (3.6))
internal energy       e(µ) with e'(µ) = ρ0T0 π(µ):  e(µ) = ρ0T0 c_p µ^{κ+1}/(κ+1), κ = R/c_v
inverse               µ(π) = (π/c_p)^{1/κ}
"""
import numpy as np


class Thermo:
    def __init__(self, cp, R, kappa, p0):
        self.cp = float(cp)
        self.R = float(R)
        self.kappa = float(kappa)
        self.p0 = float(p0)
        self.rho0T0 = self.p0 / self.R

    def exner(self, mu):
        return self.cp * np.power(np.maximum(mu, 0.0), self.kappa)

    def density_from_exner(self, pi):
        return np.power(pi / self.cp, 1.0 / self.kappa)

    def internal_energy_density(self, mu):
        k = self.kappa
        return self.rho0T0 * self.cp * np.power(np.maximum(mu, 0.0), k + 1.0) / (k + 1.0)
