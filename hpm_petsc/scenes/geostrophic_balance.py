"""A geostrophically and hydrostatically balanced 2.5D slice (§3.2.3): the column's π⁰ with a
horizontal variation,

    π⁰(x, z) = a + [1 + ε cos(2π k (x − x_lo)/L)] / max(z, z_min)²,

θ from (3.15), v = v_g from (3.13) as the discrete scheme balances it, u = w = 0 — in a
y-independent slice an exact steady state.  Optionally a uniform inertial oscillation (u0)
and the case's heating switched on and off over T."""
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..config.base import Finite, PositiveInt, Section
from ..config.hpm_schema import HPMCase, KeyedValueError
from ..initialisation.geostrophic import add_uniform_velocity, set_geostrophic_velocity
from .base import Scene


class GeostrophicSection(Section):
    amplitude: Finite = Field(0.05, description="ε: relative horizontal variation of π⁰ − a "
                                                "(|ε| < 1 keeps ∂π⁰/∂z < 0)")
    kx: PositiveInt = Field(1, description="horizontal wavenumber k of the variation")
    u0: Finite = Field(0.0, description="uniform inertial-oscillation velocity added to u")


class GeostrophicBalanceCase(HPMCase):
    problem: Literal["geostrophic_balance"]
    geostrophic: GeostrophicSection = GeostrophicSection()

    @model_validator(mode="after")
    def _slice(self):
        if not (self.grid.dim == 2 and self.velocity_dim == 3):
            raise KeyedValueError("grid.velocity_components", "geostrophic_balance is a 2.5D "
                                  "slice: 2 directions (x, z) and velocity_components: 3")
        if self.rotation.f0 == 0.0:
            raise KeyedValueError("rotation.f0", "geostrophic balance needs f0 ≠ 0")
        if not self.grid.periodic[0]:
            raise KeyedValueError("grid.periodic.0", "the slice must be periodic in x")
        if not abs(self.geostrophic.amplitude) < 1.0:
            raise KeyedValueError("geostrophic.amplitude", "|ε| must be < 1 (∂π⁰/∂z < 0)")
        return self


class GeostrophicBalance(Scene):
    name = "geostrophic_balance"
    Case = GeostrophicBalanceCase

    def pi0(self, X):
        c, s, g = self.case.column, self.case.geostrophic, self.case.grid
        L = g.upper[0] - g.lower[0]
        z = np.maximum(X[:, -1], c.z_min)
        return c.pi_offset + (1.0 + s.amplitude * np.cos(2 * np.pi * s.kx * (X[:, 0] - g.lower[0])
                                                         / L)) / (z * z)

    def set_velocities(self, run):
        set_geostrophic_velocity(run)
        if self.case.geostrophic.u0:
            add_uniform_velocity(run, self.case.geostrophic.u0, 0.0)


SCENE = GeostrophicBalance
