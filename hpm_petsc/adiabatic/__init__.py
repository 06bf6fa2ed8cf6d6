"""§2 model problems of Cotter & Reich, "Adiabatic invariance and applications".

* varying oscillator (§2.1, eq. 2.1) – O(eps) bound on |J(t) - J(0)|, Verlet step-size remark
* slow-fast system (§2.2, eqs 2.4–2.8) – adiabatic invariant, reduced energy, Rubin–Ungar limit
* two oscillators (§2.5, Fig. 2.1) – |J(t1) - J(t0)| = O(exp(-c/eps))

Modules: problems (jitted forces/invariants), integrators (verlet, yoshida4, yoshida6,
rk4, adaptive gbs), sweeps, fits, study (work precision), plots, schema (pydantic case
models) and run (``run(case, outdir, comm) -> dict``).
"""
from .schema import CASES, SlowFastCase, TwoOscillatorsCase, VaryingOscillatorCase, parse_case  # noqa: F401

__all__ = ["CASES", "SlowFastCase", "TwoOscillatorsCase", "VaryingOscillatorCase", "parse_case", "run"]


def run(case, outdir, comm):
    from .run import run as _run
    return _run(case, outdir, comm)
