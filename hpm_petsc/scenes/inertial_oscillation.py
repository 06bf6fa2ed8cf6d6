"""Inertial oscillation: the resting balanced column (3D, or a 2.5D slice) plus a uniform
horizontal velocity (u0, v0).  In a horizontally periodic f-plane domain the mean horizontal
velocity turns clockwise at the scheme's inertial frequency — exactly f for Scovel's
splitting (stepping/rotation.py) — and E_kin stays constant."""
from typing import Literal

from pydantic import Field, model_validator

from ..config.base import Finite, Section
from ..config.hpm_schema import HPMCase, KeyedValueError
from ..diagnostics.balance import turning_frequency
from ..initialisation.geostrophic import add_uniform_velocity
from .base import Scene


class InertialSection(Section):
    u0: Finite = Field(0.01, description="uniform initial u")
    v0: Finite = Field(0.0, description="uniform initial v")


class InertialOscillationCase(HPMCase):
    problem: Literal["inertial_oscillation"]
    inertial: InertialSection = InertialSection()

    @model_validator(mode="after")
    def _rotating(self):
        if self.rotation.f0 == 0.0 or self.rotation.beta != 0.0:
            raise KeyedValueError("rotation.f0", "the inertial oscillation needs an f-plane "
                                  "(f0 ≠ 0, beta = 0)")
        if not all(self.grid.periodic[:-1]):
            raise KeyedValueError("grid.periodic", "horizontally periodic directions needed "
                                  "(a uniform velocity is an exact oscillation only there)")
        if self.inertial.u0 == 0.0 and self.inertial.v0 == 0.0:
            raise KeyedValueError("inertial.u0", "u0 or v0 must be ≠ 0")
        return self


class InertialOscillation(Scene):
    name = "inertial_oscillation"
    Case = InertialOscillationCase

    def set_velocities(self, run):
        add_uniform_velocity(run, self.case.inertial.u0, self.case.inertial.v0)

    def summarize(self, run, series):
        measured = turning_frequency(series["time"], series["mean_u"], series["mean_v"])
        expected = self.case.rotation.f0  # Scovel's splitting: exact
        kin = series["kinetic"]
        return dict(inertial_frequency_measured=measured, inertial_frequency_expected=expected,
                    inertial_frequency_rel_error=abs(measured - expected) / abs(expected),
                    kinetic_energy_rel_variation=float((kin.max() - kin.min()) / kin.max()))


SCENE = InertialOscillation
