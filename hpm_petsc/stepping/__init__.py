"""Time steppers for (3.9)–(3.10): Störmer–Verlet (with Coriolis drifts) and the explicit
Runge–Kutta references, on one base (stepping/base.py: failure agreement, heating)."""
from .explicit_rk import EXTRA_FIELDS, TABLEAUS, ExplicitRK
from .rotation import make_rotation
from .base import MIDPOINT_FIELDS
from .verlet import StormerVerlet


def extra_fields(name):
    """Swarm vector fields the integrator needs besides X, V, A."""
    return EXTRA_FIELDS if name in TABLEAUS else ()


def midpoint_heating(case):
    """True if the run heats with the midpoint splitting (Störmer–Verlet only)."""
    return (case.integrator.name == "verlet" and case.heating.splitting == "midpoint"
            and case.heating.Q0 != 0.0)


def extra_scalar_fields(case):
    """Swarm scalar fields the stepper needs: π* at the particle now and one step before
    (midpoint heating, stepping/base.py)."""
    return MIDPOINT_FIELDS if midpoint_heating(case) else ()


def make_stepper(case, model, timers, heating=None, rotation=None):
    """The integrator named in the case (integrator.name)."""
    name, dt = case.integrator.name, case.time.dt
    if name == "verlet":
        return StormerVerlet(model, dt, timers, heating, case.heating.splitting, rotation)
    return ExplicitRK(name, model, dt, timers, heating)


__all__ = ["make_stepper", "make_rotation", "extra_fields", "extra_scalar_fields",
           "midpoint_heating", "StormerVerlet", "ExplicitRK"]
