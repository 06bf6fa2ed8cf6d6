"""The hydrostatic column of §3.2.4 (d = 1, 2, 3; homogeneous in the horizontal): the paper's
π⁰ = 10 + 1/z², at rest or with the case's smooth perturbation, probes optional."""
from typing import Literal

from ..config.hpm_schema import HPMCase
from .base import Scene


class HydrostaticColumnCase(HPMCase):
    problem: Literal["hydrostatic_column"]


class HydrostaticColumn(Scene):
    name = "hydrostatic_column"
    Case = HydrostaticColumnCase


SCENE = HydrostaticColumn
