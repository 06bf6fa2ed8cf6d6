"""Pydantic v2 case models for the §2 model problems.

Every field has a default, so ``problem: two_oscillators`` alone is a valid case.
Leaf paths joined with "_" are unique (``-time_dt``, ``-integrator_name``,
``-physics_eps_min``, ...) for the PETSc-option overrides of the CLI.
"""
from typing import Annotated, List, Literal, Optional

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from .problems import vo_omega

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
IntegratorName = Literal["verlet", "yoshida4", "yoshida6", "rk4", "gbs"]
Spacing = Literal["linear", "log", "inverse"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class _EpsSweep(_Strict):
    """eps values: ``eps_list`` if given, else ``eps_count`` values in [eps_min, eps_max]."""
    eps_min: Positive
    eps_max: Positive
    eps_count: Annotated[int, Field(ge=1, le=100000)]
    eps_spacing: Spacing
    eps_list: Optional[List[Positive]] = None

    @model_validator(mode="after")
    def _check_range(self):
        if self.eps_list is not None and len(self.eps_list) == 0:
            raise ValueError("eps_list must not be empty")
        if self.eps_list is None:
            if self.eps_max < self.eps_min:
                raise ValueError("need eps_min <= eps_max")
            if self.eps_count > 1 and not self.eps_max > self.eps_min:
                raise ValueError("need eps_min < eps_max for more than one eps value")
        return self

    def values(self):
        from .sweeps import eps_grid
        if self.eps_list is not None:
            return np.asarray(self.eps_list, dtype=float)
        return eps_grid(self.eps_min, self.eps_max, self.eps_count, self.eps_spacing)


class Integrator(_Strict):
    """``name`` selects the method; rtol/atol/columns only matter for the adaptive gbs."""
    name: IntegratorName = "yoshida6"
    rtol: Annotated[float, Field(gt=0, lt=1, allow_inf_nan=False)] = 1e-14
    atol: Positive = 1e-16
    columns: Annotated[int, Field(ge=2, le=12)] = 8


class _Time(_Strict):
    t0: Finite
    t1: Finite
    steps_per_period: Annotated[int, Field(ge=4, le=10 ** 6)]
    dt: Optional[Positive] = None    # fixed step for every eps (overrides steps_per_period)

    @model_validator(mode="after")
    def _check_interval(self):
        if not self.t1 > self.t0:
            raise ValueError(f"need t1 > t0 (got t0={self.t0}, t1={self.t1})")
        return self


class Output(_Strict):
    dir: str = "output/case"
    plot: bool = True


# ---------------------------------------------------------------------------
# §2.1 varying oscillator
# ---------------------------------------------------------------------------

class VOPhysics(_EpsSweep):
    eps_min: Positive = 1e-3
    eps_max: Positive = 0.1
    eps_count: Annotated[int, Field(ge=1, le=100000)] = 25
    eps_spacing: Spacing = "log"
    omega: Literal["sin", "tanh", "linear", "gauss"] = "sin"   # see problems.OMEGA_KINDS
    omega_a: Finite = 0.5
    omega_b: Finite = 1.0
    y0: Finite = 0.0
    v0: Finite = 1.0

    @model_validator(mode="after")
    def _nonzero(self):
        if self.y0 == 0.0 and self.v0 == 0.0:
            raise ValueError("y0 = v0 = 0 gives J = 0; choose nonzero initial data")
        return self


class VOTime(_Time):
    t0: Finite = 0.0
    t1: Finite = 1.0
    steps_per_period: Annotated[int, Field(ge=4, le=10 ** 6)] = 64


class VerletTable(_Strict):
    """Störmer–Verlet with dt = dt_eps * eps versus dt = dt_eps2 * eps^2 (§2.1 remark)."""
    enabled: bool = True
    dt_eps: Annotated[float, Field(gt=0, le=1.0, allow_inf_nan=False)] = 0.2
    dt_eps2: Positive = 2.0
    eps_list: List[Positive] = Field(default_factory=lambda: [0.1, 0.03, 0.01, 0.003, 0.001])


class VaryingOscillatorCase(_Strict):
    problem: Literal["varying_oscillator"] = "varying_oscillator"
    physics: VOPhysics = Field(default_factory=VOPhysics)
    time: VOTime = Field(default_factory=VOTime)
    integrator: Integrator = Field(default_factory=Integrator)
    verlet: VerletTable = Field(default_factory=VerletTable)
    output: Output = Field(default_factory=lambda: Output(dir="output/varying_oscillator"))

    @model_validator(mode="after")
    def _omega_positive(self):
        t = np.linspace(self.time.t0, self.time.t1, 20001)
        w = vo_omega(t, self.physics.omega, self.physics.omega_a, self.physics.omega_b)
        if not np.all(np.isfinite(w)) or w.min() <= 0:
            raise ValueError("omega(t) must stay positive on [t0, t1]")
        return self


# ---------------------------------------------------------------------------
# §2.2 slow-fast system
# ---------------------------------------------------------------------------

class SFPhysics(_EpsSweep):
    eps_min: Positive = 3e-3
    eps_max: Positive = 0.1
    eps_count: Annotated[int, Field(ge=1, le=100000)] = 13
    eps_spacing: Spacing = "log"
    k: Literal["quadratic", "exp", "cosh"] = "quadratic"   # K(x): 1+a x^2, exp(a x), cosh(a x)
    k_a: Finite = 1.0
    v_k: Finite = 1.0       # V(x, y) = v_k x^2/2 + v_q x^4/4 + v_g x y
    v_q: Finite = 0.0
    v_g: Finite = 0.0
    x0: Finite = 1.0
    v0: Finite = 0.0        # x'(0)
    j0: Positive = 1.0      # J(0), held fixed as eps varies
    phase: Finite = 0.0     # angle of the fast oscillation at t0 (0: y(0)=0, y'(0)=O(1))

    @model_validator(mode="after")
    def _k_positive(self):
        if self.k == "quadratic" and self.k_a < 0:
            raise ValueError("K(x) = 1 + k_a x^2 needs k_a >= 0 to stay positive")
        if abs(self.k_a * self.x0) > 50:
            raise ValueError("K(x0) too large (|k_a x0| > 50)")
        return self


class SFTime(_Time):
    t0: Finite = 0.0
    t1: Finite = 1.0
    steps_per_period: Annotated[int, Field(ge=4, le=10 ** 6)] = 64


class SlowFastCase(_Strict):
    problem: Literal["slow_fast"] = "slow_fast"
    physics: SFPhysics = Field(default_factory=SFPhysics)
    time: SFTime = Field(default_factory=SFTime)
    integrator: Integrator = Field(default_factory=Integrator)
    output: Output = Field(default_factory=lambda: Output(dir="output/slow_fast"))


# ---------------------------------------------------------------------------
# §2.5 two oscillators
# ---------------------------------------------------------------------------

class TOPhysics(_EpsSweep):
    eps_min: Positive = 0.04
    eps_max: Positive = 0.1
    eps_count: Annotated[int, Field(ge=1, le=100000)] = 25
    eps_spacing: Spacing = "linear"


class TOTime(_Time):
    t0: Finite = -10.0
    t1: Finite = 10.0
    steps_per_period: Annotated[int, Field(ge=4, le=10 ** 6)] = 200


class TwoOscillatorsCase(_Strict):
    problem: Literal["two_oscillators"] = "two_oscillators"
    physics: TOPhysics = Field(default_factory=TOPhysics)
    time: TOTime = Field(default_factory=TOTime)
    integrator: Integrator = Field(default_factory=Integrator)
    output: Output = Field(default_factory=lambda: Output(dir="output/two_oscillators"))


CASES = {"varying_oscillator": VaryingOscillatorCase, "slow_fast": SlowFastCase,
         "two_oscillators": TwoOscillatorsCase}


def parse_case(data):
    """Validate a dict (e.g. loaded from YAML) into the matching case model."""
    if not isinstance(data, dict) or "problem" not in data:
        raise ValueError("case needs a 'problem' key")
    name = data["problem"]
    if name not in CASES:
        raise ValueError(f"unknown problem {name!r}; choose from {sorted(CASES)}")
    return CASES[name].model_validate(data)
