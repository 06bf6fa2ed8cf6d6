"""Time steppers for (3.9)–(3.10): Störmer–Verlet (with Coriolis drifts) and the explicit
Runge–Kutta references, on one base (stepping/base.py: failure agreement, heating)."""
from .explicit_rk import EXTRA_FIELDS, TABLEAUS, ExplicitRK
from .rotation import make_rotation
from .verlet import StormerVerlet


def extra_fields(name):
    """Swarm vector fields the integrator needs besides X, V, A."""
    return EXTRA_FIELDS if name in TABLEAUS else ()


def make_stepper(case, model, timers, heating=None, rotation=None):
    """The integrator named in the case (integrator.name)."""
    name, dt = case.integrator.name, case.time.dt
    if name == "verlet":
        return StormerVerlet(model, dt, timers, heating, case.heating.splitting, rotation)
    return ExplicitRK(name, model, dt, timers, heating)


__all__ = ["make_stepper", "make_rotation", "extra_fields", "StormerVerlet", "ExplicitRK"]
