"""Schema shared by every particle-mesh (HPM) scene: grid, thermodynamics, rotation, the
hydrostatic background of §3.2.4, smoothing, heating, integrator, time, output.

A scene (hpm_petsc/scenes/NAME.py) subclasses `HPMCase` with `problem: Literal["NAME"]` and
its own sections.  Conventions: the last direction is the vertical one (gravity acts along
it); node i of direction a sits at lower[a] + i·Δ_a, Δ_a = (upper[a] − lower[a]) / cells[a].
Velocities have `grid.velocity_components` components: d, or 3 in a 2.5D slice (d = 2,
positions (x, z), velocity (u, v, w), nothing depends on y).
"""
from typing import Annotated, List, Literal, Optional

from pydantic import Field, model_validator

from .base import (Finite, NonNegative, NonNegativeInt, OutputSection, Positive,
                   PositiveInt, Section)


class KeyedValueError(ValueError):
    """A cross-field check that knows which key it is about."""

    def __init__(self, key, message):
        self.key = key
        super().__init__(message)


class GridSection(Section):
    lower: List[Finite] = Field([0.25], min_length=1, max_length=3,
                                description="domain lower corner, one value per direction")
    upper: List[Finite] = Field([3.25], min_length=1, max_length=3,
                                description="domain upper corner")
    cells: List[Annotated[int, Field(gt=0, le=65536)]] = Field(
        [64], min_length=1, max_length=3, description="grid cells per direction")
    periodic: List[bool] = Field([False], min_length=1, max_length=3,
                                 description="periodic (true) or reflecting walls (false)")
    order: Literal[1, 2, 3] = Field(3, description="B-spline order of the basis ψ_i (3 = cubic)")
    velocity_components: Optional[Literal[1, 2, 3]] = Field(
        None, description="velocity components: null = one per direction; 3 with 2 directions "
                          "= a 2.5D (x, z) slice with velocity (u, v, w)")
    balance: bool = Field(False, description="split the vertical direction among the ranks by "
                                             "the initial particles per layer, not by nodes")

    @property
    def dim(self):
        return len(self.cells)

    @property
    def spacing(self):
        return [(u - l) / c for l, u, c in zip(self.lower, self.upper, self.cells)]


EARTH = dict(g=9.81, cp=1004.5, R=287.0, p0=1.0e5, kappa=None)


class PhysicsSection(Section):
    """Thermodynamic constants.  For a perfect gas κ = R/c_v = R/(c_p − R): give c_p and R and
    leave kappa null to derive it.  The paper's nondimensional set g = c_p = R = κ = p0 = 1
    (the default) has an independent κ (c_p − R would be 0); any other κ that disagrees with
    R/(c_p − R) must be declared with kappa_independent: true.  preset: earth fills in the SI
    values g = 9.81 m/s², c_p = 1004.5 J/(kg K), R = 287 J/(kg K), p0 = 1e5 Pa, κ derived
    (keys given next to it override them)."""

    preset: Literal["paper", "earth"] = Field("paper", description="paper: the nondimensional "
                                              "set; earth: SI constants of dry air")
    g: NonNegative = Field(1.0, description="gravitational acceleration")
    cp: Positive = Field(1.0, description="specific heat at constant pressure c_p")
    R: Positive = Field(1.0, description="gas constant R")
    kappa: Optional[Positive] = Field(1.0, description="R/c_v, exponent of Exner's function "
                                      "π = c_p µ^(R/c_v); null: derived as R/(c_p − R)")
    kappa_independent: bool = Field(False, description="κ is a free parameter, not R/(c_p − R) "
                                                      "(implied for the paper's all-ones set)")
    p0: Positive = Field(1.0, description="reference pressure p0 (ρ0T0 = p0/R)")

    @model_validator(mode="before")
    @classmethod
    def _preset(cls, data):
        if isinstance(data, dict) and data.get("preset") == "earth":
            data = {**EARTH, **data}
        return data

    @property
    def paper_set(self):
        return self.cp == self.R == self.kappa == 1.0

    @model_validator(mode="after")
    def _perfect_gas(self):
        derived = self.R / (self.cp - self.R) if self.cp > self.R else None
        if self.kappa is None:
            if derived is None:
                raise KeyedValueError("physics.cp", f"must exceed R = {self.R} to derive "
                                      "κ = R/(c_p − R) (c_v = c_p − R > 0)")
            object.__setattr__(self, "kappa", derived)
        elif not (self.kappa_independent or self.paper_set):
            if derived is None or abs(self.kappa - derived) > 1e-9 * derived:
                want = f"R/(c_p − R) = {derived:.6g}" if derived else "no valid R/(c_p − R)"
                raise KeyedValueError("physics.kappa", f"{self.kappa} is inconsistent with "
                                      f"c_p = {self.cp}, R = {self.R} ({want}): set kappa: null "
                                      "to derive it, or kappa_independent: true to keep it")
        return self


class RotationSection(Section):
    """Coriolis −f k×v of (3.1): f-plane f = f0, β-plane f = f0 + β (y − y0) (3D, walls in y)."""

    f0: Finite = Field(0.0, description="Coriolis parameter f0 (0 = no rotation, no Coriolis step)")
    beta: Finite = Field(0.0, description="β of the β-plane f = f0 + β (y − y0) (3D, walls in y)")
    y0: Optional[Finite] = Field(None, description="reference latitude y0 of the β-plane "
                                                   "(null: mid-channel)")

    @property
    def on(self):
        return self.f0 != 0.0 or self.beta != 0.0


class BackgroundSection(Section):
    """The resting atmosphere the particles are balanced in (initialisation/profiles.py):
    paper: π⁰ = pi_offset + 1/z² (column section); uniform_N: θ̄ = θ0 e^{N²(z − z_s)/g};
    isothermal: T = T0.  Optionally a uniform mean wind U in x; with f ≠ 0 the Coriolis
    step turns the departure v − U x̂ (the background's geostrophic force f U in v, held
    exactly)."""

    kind: Literal["paper", "uniform_N", "isothermal"] = Field(
        "paper", description="background profile")
    N2: Finite = Field(1.0e-4, description="uniform_N: buoyancy frequency squared N² (1/s²)")
    theta0: Positive = Field(300.0, description="uniform_N: potential temperature at z_surface")
    T0: Positive = Field(250.0, description="isothermal: temperature")
    p_surface: Optional[Positive] = Field(None, description="pressure at z_surface "
                                                            "(null: physics.p0)")
    z_surface: Finite = Field(0.0, description="height of the surface (p = p_surface)")
    U: Finite = Field(0.0, description="uniform mean wind in x (periodic x)")
    dbdy: Finite = Field(0.0, description="∂b/∂y of a 2.5D slice with f (the Eady problem): "
                                          "θ_k = θ_k(0)(1 − (∂b/∂y) y_k/g), dy_k/dt = v_k, and "
                                          "the thermal wind U(z) = U + Λ(z − z_shear), "
                                          "Λ = −(∂b/∂y)/f, with its geostrophic force")
    z_shear: Optional[Finite] = Field(None, description="height where U(z) = U (null: the "
                                                        "middle of the grid's vertical extent)")

    @property
    def si(self):
        return self.kind != "paper"


class ColumnSection(Section):
    """§3.2.4: π⁰(z) = pi_offset + 1/z², particles from z_start upward every spacing·Δz."""

    pi_offset: Positive = Field(10.0, description="π⁰_i = pi_offset + 1/z_i²")
    z_min: Positive = Field(0.25, description="π⁰ uses max(z, z_min): finite at nodes below "
                                              "the particles")
    z_start: Finite = Field(0.5, description="Z_k(0) = z_start + k·spacing·Δz, k = 1, 2, ...")
    spacing: Annotated[float, Field(ge=1e-3, allow_inf_nan=False)] = Field(
        0.25, description="vertical particle spacing in units of Δz")
    z_end: Optional[Finite] = Field(2.5, description="particles only below this height "
                                                     "(null: up to the top wall)")
    per_cell: Annotated[int, Field(gt=0, le=64)] = Field(
        4, description="particles per cell per horizontal direction")
    balance_correction: bool = Field(
        True, description="use π_i(t) + π⁰_i − π_i(0) in the force (exact balance at t = 0)")


class PerturbationSection(Section):
    kind: Literal["none", "velocity", "displacement"] = Field(
        "none", description="smooth initial perturbation of all massive particles")
    amplitude: NonNegative = Field(0.0, description="velocity or displacement amplitude")
    mode: PositiveInt = Field(1, description="vertical half-wavelengths across the column")
    kx: NonNegativeInt = Field(0, description="horizontal wavenumber: factor cos(2π kx x/L_x) "
                                              "(d > 1)")


class ProbeSection(Section):
    """A massless test particle (m = 0: it feels the field and does not change it)."""

    z: Finite = Field(description="equilibrium height")
    dz: Finite = Field(0.0, description="initial vertical displacement")
    x: List[Finite] = Field([], description="horizontal position (d > 1), default mid-domain")


class SmoothingSection(Section):
    alpha: NonNegative = Field(0.0, description="Helmholtz smoothing length α of (3.11); 0 = off")
    alpha_horizontal: Optional[NonNegative] = Field(
        None, description="α in the horizontal directions, (1 − α_h²∇_h² − α²∂_z²)⁻¹, for "
                          "cells much wider than tall (null: alpha in every direction)")

    def lengths(self, dim):
        """α per direction (the last is the vertical)."""
        h = self.alpha if self.alpha_horizontal is None else self.alpha_horizontal
        return [float(h)] * (dim - 1) + [float(self.alpha)]

    @property
    def on(self):
        return self.alpha > 0.0 or bool(self.alpha_horizontal)
    levels: PositiveInt = Field(1, description="multigrid levels of the smoother (cells must "
                                                "be divisible by 2^(levels-1))")
    rtol: Positive = Field(1e-10, description="relative tolerance of the smoothing solve")
    consistent: bool = Field(True, description="apply the smoother a second time, to π, so the "
                                               "force is the exact gradient of E (false: for "
                                               "the energy study only)")
    solver: Literal["mg", "fft", "cholesky", "auto"] = Field(
        "mg", description="mg: CG + geometric MG (-smooth_* options); fft: exact, FFT in the "
                          "periodic directions + tridiagonal solve in z (every direction but the "
                          "last periodic); cholesky: exact, factorised once (MUMPS in parallel); "
                          "auto: fft where the grid allows it, else mg")


class HeatingSection(Section):
    """Diabatic heating (3.7), the conveyor belt of §3.2.4:
    Q = Q0 · s(t) · [G(x − heat_centre) − G(x − cool_centre)], G a Gaussian of width sigma;
    dθ/dt = Q/π (rate: exner) or Q (rate: theta)."""

    Q0: Finite = Field(0.0, description="heating amplitude; 0 = no heating (no substep)")
    sigma: Positive = Field(0.5, description="width σ of the Gaussians")
    heat_centre: List[Finite] = Field([4.71238898038469, 3.141592653589793],
                                      description="centre of the heating (x, z)")
    cool_centre: List[Finite] = Field([1.5707963267948966, 3.141592653589793],
                                      description="centre of the cooling (x, z)")
    period: Positive = Field(30.0, description="activation period T")
    profile: Literal["sin2", "bump"] = Field(
        "sin2", description="s(t): sin²(πt/T) on [0, T] or a C∞ bump; zero after T")
    rate: Literal["exner", "theta"] = Field(
        "exner", description="exner: dθ/dt = Q/π, the paper's (3.7); theta: dθ/dt = Q, a "
                             "prescribed θ tendency (each θ_k a slow function of time, as "
                             "§3.2.3's argument for E_os/ω assumes)")
    targets: Literal["all", "probes"] = Field(
        "all", description="the particles heated: all, or only the massless probes (a parcel "
                           "heated in an environment that stays at rest: the E_os/ω study)")
    splitting: Literal["midpoint", "strang", "lagged"] = Field(
        "midpoint", description="midpoint: heating at mid-drift, a particle pass (one "
                                "force evaluation per step, second order; Störmer–Verlet); "
                                "strang: force re-evaluated after heating (2 per step); "
                                "lagged: one force evaluation per step, first order")


class IntegratorSection(Section):
    name: Literal["verlet", "heun", "rk4"] = Field(
        "verlet", description="Störmer–Verlet (symplectic) or explicit non-symplectic Heun / RK4")
    sort_every: NonNegativeInt = Field(
        50, description="reorder each rank's particles by cell every N steps (0 = never); the "
        "cubic 2D gather then runs cell by cell, vectorised; no effect on the values")


class TimeSection(Section):
    dt: Positive = Field(0.01, description="time step Δt")
    steps: PositiveInt = Field(1000, description="number of time steps")


class HPMCase(Section):
    """Sections every HPM scene has; a scene adds `problem: Literal[...]` and its own."""

    problem: str
    grid: GridSection = GridSection()
    physics: PhysicsSection = PhysicsSection()
    background: BackgroundSection = BackgroundSection()
    rotation: RotationSection = RotationSection()
    column: ColumnSection = ColumnSection()
    perturbation: PerturbationSection = PerturbationSection()
    probes: List[ProbeSection] = Field([], description="massless test particles")
    smoothing: SmoothingSection = SmoothingSection()
    heating: HeatingSection = HeatingSection()
    integrator: IntegratorSection = IntegratorSection()
    time: TimeSection = TimeSection()
    output: OutputSection = OutputSection()

    @model_validator(mode="after")
    def _consistent(self):
        g = self.grid
        d = len(g.cells)
        for key in ("lower", "upper", "periodic"):
            if len(getattr(g, key)) != d:
                raise KeyedValueError(f"grid.{key}", f"needs {d} values, one per direction "
                                      f"(grid.cells has {d})")
        if d > 3:
            raise KeyedValueError("grid.cells", "at most 3 directions")
        for a in range(d):
            if not g.upper[a] > g.lower[a]:
                raise KeyedValueError(f"grid.upper.{a}", "must be greater than grid.lower")
        if g.periodic[-1]:
            raise KeyedValueError(f"grid.periodic.{d - 1}", "the vertical (last) direction "
                                  "must have walls (false)")
        for a in range(d):
            need = 2 if g.periodic[a] else 1
            if g.cells[a] < need + 3:
                raise KeyedValueError(f"grid.cells.{a}", "needs at least 5 cells")
        if g.lower[-1] < 0 and not self.background.si:
            raise KeyedValueError(f"grid.lower.{d - 1}", "must be ≥ 0 (π⁰ = a + 1/z²)")
        dz = g.spacing[-1]
        c = self.column
        if c.z_min > c.z_start and not self.background.si:
            raise KeyedValueError("column.z_min", "must not exceed column.z_start: the clamp "
                                  "would change π⁰ where the particles are")
        if not (g.lower[-1] <= c.z_start and c.z_start + c.spacing * dz < g.upper[-1]):
            raise KeyedValueError("column.z_start", f"particles would start outside the grid "
                                  f"[{g.lower[-1]}, {g.upper[-1]}]")
        if c.z_end is not None and not c.z_start < c.z_end <= g.upper[-1]:
            raise KeyedValueError("column.z_end", f"must lie in (column.z_start, grid top] = "
                                  f"({c.z_start}, {g.upper[-1]}]")
        if not self.physics.g > 0:
            raise KeyedValueError("physics.g", "must be > 0: the column's θ comes from "
                                  "hydrostatic balance θ ∂π⁰/∂z = −g")
        for n, p in enumerate(self.probes):
            if not (g.lower[-1] < p.z + p.dz < g.upper[-1] and g.lower[-1] < p.z < g.upper[-1]):
                raise KeyedValueError(f"probes.{n}.z", f"probe outside the grid "
                                      f"({g.lower[-1]}, {g.upper[-1]})")
            if p.x and len(p.x) != d - 1:
                raise KeyedValueError(f"probes.{n}.x", f"needs {d - 1} values")
            for a, xa in enumerate(p.x):
                if not g.lower[a] <= xa < g.upper[a]:
                    raise KeyedValueError(f"probes.{n}.x.{a}", "probe outside the grid")
        if (self.smoothing.solver == "fft" and self.smoothing.on
                and not all(g.periodic[:-1])):
            raise KeyedValueError("smoothing.solver", "fft needs every direction but the last "
                                  "periodic (grid.periodic): use mg, cholesky or auto")
        lv = self.smoothing.levels
        for a in range(d):
            if g.cells[a] % (2 ** (lv - 1)) != 0:
                raise KeyedValueError(f"grid.cells.{a}", f"{g.cells[a]} cells cannot be coarsened "
                                      f"over smoothing.levels = {lv} multigrid levels (needs a "
                                      f"multiple of {2 ** (lv - 1)})")
            if g.cells[a] // (2 ** (lv - 1)) < 2:
                raise KeyedValueError("smoothing.levels", "too many levels for this grid")
        h = self.heating
        if h.Q0 != 0.0:
            for key in ("heat_centre", "cool_centre"):
                if len(getattr(h, key)) != d:
                    raise KeyedValueError(f"heating.{key}", f"needs {d} values (x, ..., z)")
            if h.targets == "probes" and not self.probes:
                raise KeyedValueError("heating.targets", "'probes' needs probes (the probes "
                                      "section is empty)")
        if self.perturbation.kind != "none" and self.perturbation.amplitude == 0.0:
            raise KeyedValueError("perturbation.amplitude", f"must be > 0 for kind "
                                  f"'{self.perturbation.kind}'")
        self._check_rotation(d)
        self._check_background(d)
        return self

    def thermal_wind(self):
        """(U, Λ, z_shear) of the background wind U(z) = U + Λ(z − z_shear)."""
        b, g = self.background, self.grid
        shear = -b.dbdy / self.rotation.f0 if b.dbdy != 0.0 else 0.0
        zs = b.z_shear if b.z_shear is not None else 0.5 * (g.lower[-1] + g.upper[-1])
        return float(b.U), float(shear), float(zs)

    def _check_background(self, d):
        b, g = self.background, self.grid
        if b.dbdy != 0.0:
            if not (d == 2 and self.velocity_dim == 3):
                raise KeyedValueError("background.dbdy", "a y-gradient of buoyancy lives in a "
                                      "2.5D slice (grid.velocity_components: 3)")
            if self.rotation.f0 == 0.0:
                raise KeyedValueError("background.dbdy", "needs f0 ≠ 0 (thermal-wind balance "
                                      "Λ = −(∂b/∂y)/f)")
            if not g.periodic[0]:
                raise KeyedValueError("background.dbdy", "needs periodic x")
        if b.U != 0.0 or b.dbdy != 0.0:
            if d == 1:
                raise KeyedValueError("background.U", "a 1D column has no horizontal wind")
            if not g.periodic[0]:
                raise KeyedValueError("background.U", "a mean wind needs periodic x "
                                      "(grid.periodic.0: true)")
            if self.rotation.on and (self.rotation.beta != 0.0
                                     or (d == 3 and not g.periodic[1])):
                raise KeyedValueError("background.U", "a mean wind with f needs the f-plane "
                                      "with periodic y (or the 2.5D slice): its geostrophic "
                                      "force is not resolved in a walled channel")
            if self.integrator.name != "verlet":
                raise KeyedValueError("background.U", "a mean wind runs with verlet")
        if not b.si:
            return
        if b.kind == "uniform_N":
            if b.N2 < 0.0:
                raise KeyedValueError("background.N2", f"N² = {b.N2:g} < 0: θ̄ decreases with "
                                      "height, a statically unstable profile has no rest state")
            from ..initialisation.profiles import top_of_atmosphere
            top = top_of_atmosphere(self.physics, b)
            if not top > g.upper[-1]:
                raise KeyedValueError("background.theta0", f"π⁰ reaches 0 at z = {top:.5g}, "
                                      f"below the grid top {g.upper[-1]:g}: the atmosphere "
                                      f"of θ0 = {b.theta0:g}, N² = {b.N2:g} ends there; raise "
                                      "theta0, lower N2 or the top")
        if not self.physics.cp > self.physics.R:
            raise KeyedValueError("physics.cp", f"c_p = {self.physics.cp:g} must exceed "
                                  f"R = {self.physics.R:g} for the {b.kind} background "
                                  "(c_v = c_p − R > 0)")

    @property
    def velocity_dim(self):
        return self.grid.velocity_components or self.grid.dim

    def _check_rotation(self, d):
        vc = self.grid.velocity_components
        if vc is not None and vc != d and not (d == 2 and vc == 3):
            raise KeyedValueError("grid.velocity_components", f"must be {d} (one per direction)"
                                  + (" or 3 (a 2.5D slice)" if d == 2 else ""))
        if self.integrator.name != "verlet" and self.velocity_dim != d:
            raise KeyedValueError("integrator.name", f"'{self.integrator.name}' supports one "
                                  "velocity component per direction only (no 2.5D slice)")
        r = self.rotation
        if not r.on:
            return
        if d == 1:
            raise KeyedValueError("rotation.f0" if r.f0 else "rotation.beta",
                                  "a 1D column has no rotation (f needs horizontal velocity)")
        if self.velocity_dim != 3:
            raise KeyedValueError("rotation.f0", "rotation needs the velocity (u, v, w): a 3D "
                                  "grid, or grid.velocity_components: 3 for a 2.5D slice")
        if r.beta != 0.0:
            if d != 3:
                raise KeyedValueError("rotation.beta", "the β-plane needs a 3D grid (y varies)")
            if self.grid.periodic[1]:
                raise KeyedValueError("rotation.beta", "the β-plane needs walls in y "
                                      "(grid.periodic: [.., false, false])")
            if r.y0 is not None and not self.grid.lower[1] <= r.y0 <= self.grid.upper[1]:
                raise KeyedValueError("rotation.y0", "must lie in the channel [lower, upper] in y")
        if self.integrator.name != "verlet":
            raise KeyedValueError("integrator.name", f"'{self.integrator.name}' has no Coriolis "
                                  "term; rotation runs with verlet")
