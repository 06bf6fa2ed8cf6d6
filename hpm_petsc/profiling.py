"""PETSc log events (visible in -log_view) plus wall-clock totals for summary.json.

    timers = Timers(("deposit", "exner", ...))
    with timers("deposit"): ...
"""
import time
from contextlib import contextmanager

from petsc4py import PETSc

EVENTS = ("deposit", "smooth", "exner", "gather", "push", "heat", "migrate", "sort", "diagnostics",
          "output")


class Timers:
    def __init__(self, names=EVENTS):
        self.events = {n: PETSc.Log.Event(f"hpm_{n}") for n in names}
        self.totals = {n: 0.0 for n in names}

    @contextmanager
    def __call__(self, name):
        ev = self.events[name]
        ev.begin()
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.totals[name] += time.perf_counter() - t0
            ev.end()

    def report(self, since=None):
        """Seconds per stage (those that ran); since: a snapshot() taken earlier, to report
        only what ran after it (e.g. the time loop without the set-up)."""
        base = since or {}
        return {k: round(v - base.get(k, 0.0), 6) for k, v in self.totals.items()
                if v - base.get(k, 0.0) > 0.0}

    def snapshot(self):
        return dict(self.totals)


@contextmanager
def stage(name):
    """A PETSc log stage (setup, timestepping, output) as a context manager."""
    st = PETSc.Log.Stage(name)
    st.push()
    try:
        yield
    finally:
        st.pop()
