"""A balanced anomaly on the β-plane: a 3D channel (periodic x, walls in y and z), f = f0 +
β(y − y0), the column's π⁰ with a Gaussian anomaly,

    π⁰(x, y, z) = a + [1 + ε exp(−|r − r_c|²/(2σ²))] / max(z, z_min)²,  r = (x, y) (x periodic),

θ from hydrostatic balance (3.15) and (u, v) = (u_g, v_g) of (3.13)–(3.14) as the discrete
scheme balances them with the local f.  The anomaly then drifts westward (a Rossby wave)."""
from typing import List, Literal, Optional

import numpy as np
from pydantic import Field, model_validator

from ..config.base import Finite, Positive, Section
from ..config.hpm_schema import HPMCase, KeyedValueError
from ..initialisation.geostrophic import set_geostrophic_velocity
from .base import Scene


class AnomalySection(Section):
    amplitude: Finite = Field(0.05, description="ε: relative size of the anomaly of π⁰ − a")
    sigma: Positive = Field(0.8, description="horizontal width σ of the Gaussian")
    centre: Optional[List[Finite]] = Field(None, min_length=2, max_length=2,
                                           description="(x, y) of the anomaly (null: centre)")


class BetaPlaneCase(HPMCase):
    problem: Literal["beta_plane"]
    anomaly: AnomalySection = AnomalySection()

    @model_validator(mode="after")
    def _channel(self):
        if self.grid.dim != 3 or self.grid.periodic[1] or not self.grid.periodic[0]:
            raise KeyedValueError("grid.periodic", "beta_plane is a 3D channel: periodic x, "
                                  "walls in y and z")
        if self.rotation.f0 == 0.0 and self.rotation.beta == 0.0:
            raise KeyedValueError("rotation.f0", "the β-plane needs f0 or beta ≠ 0")
        if not abs(self.anomaly.amplitude) < 1.0:
            raise KeyedValueError("anomaly.amplitude", "|ε| must be < 1 (∂π⁰/∂z < 0)")
        return self


class BetaPlane(Scene):
    name = "beta_plane"
    Case = BetaPlaneCase

    def pi0(self, X):
        c, a, g = self.case.column, self.case.anomaly, self.case.grid
        centre = a.centre or [0.5 * (g.lower[i] + g.upper[i]) for i in (0, 1)]
        Lx = g.upper[0] - g.lower[0]
        dx = X[:, 0] - centre[0]
        dx -= Lx * np.round(dx / Lx)
        dy = X[:, 1] - centre[1]
        z = np.maximum(X[:, -1], c.z_min)
        bump = np.exp(-(dx * dx + dy * dy) / (2.0 * a.sigma ** 2))
        return c.pi_offset + (1.0 + a.amplitude * bump) / (z * z)

    def set_velocities(self, run):
        set_geostrophic_velocity(run)


SCENE = BetaPlane
