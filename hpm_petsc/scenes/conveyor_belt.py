"""The conveyor belt of §3.2.4 (Figs 3.1–3.2): the column in a vertical slice, heated near
(3π/2, π) and cooled near (π/2, π), switched on and off over T (`heating` section).  With
rotation (3D or 2.5D) it is the rotating conveyor belt.  Its measure of adiabatic return:
E_kin(T)/max E_kin, and with rotation E_ag(T)/max E_ag (the flow returns to a balanced
vortex, not to rest)."""
from typing import Literal

import numpy as np

from ..config.hpm_schema import HPMCase
from .base import Scene


class ConveyorBeltCase(HPMCase):
    problem: Literal["conveyor_belt"]


class ConveyorBelt(Scene):
    name = "conveyor_belt"
    Case = ConveyorBeltCase

    def summarize(self, run, series):
        out = {}
        for key in ("kinetic", "ageostrophic_energy"):
            if key in series and len(series[key]):
                top = float(np.max(series[key]))
                out[f"{key}_return"] = float(series[key][-1]) / top if top > 0 else 0.0
        return out


SCENE = ConveyorBelt
