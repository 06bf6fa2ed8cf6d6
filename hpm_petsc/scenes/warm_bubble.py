"""A warm bubble: the resting column with θ raised by ε·G(x) inside a Gaussian of width σ,
the masses lowered by the same factor so that m_k θ_k — hence µ and π — are unchanged (a
pressure-neutral bubble, lighter than its surroundings); it rises.  The example of
docs/scenes.md: this file and cases/warm_bubble.yaml are all it took."""
from typing import List, Literal

import numpy as np
from pydantic import Field

from ..config.base import Finite, Positive, Section
from ..config.hpm_schema import HPMCase
from .base import Scene


class BubbleSection(Section):
    amplitude: Finite = Field(0.01, description="ε: relative θ excess at the centre")
    sigma: Positive = Field(0.5, description="width σ of the Gaussian")
    centre: List[Finite] = Field([3.14159, 2.0], description="centre (x, [y,] z)")


class WarmBubbleCase(HPMCase):
    problem: Literal["warm_bubble"]
    bubble: BubbleSection = BubbleSection()


class WarmBubble(Scene):
    name = "warm_bubble"
    Case = WarmBubbleCase

    def perturb(self, run):
        b = self.case.bubble
        with run.particles.fields("X", "mass", "theta") as (X, m, th):
            r2 = np.sum((X - np.asarray(b.centre)) ** 2, axis=1)
            factor = 1.0 + b.amplitude * np.exp(-r2 / (2.0 * b.sigma ** 2))
            massive = m > 0
            th[massive] *= factor[massive]
            m[massive] /= factor[massive]


SCENE = WarmBubble
