"""The two ways a run ends early.

CaseError        bad input (case file or option): one line, exit status 2.
SimulationError  a blow-up detected during time stepping: one line naming the step and the
                 likely cause, exit status 3; the output written so far is kept and closed
                 (diagnostics.h5, fields.h5, summary.json with "status": "blow-up").
"""

EXIT_BAD_INPUT = 2
EXIT_BLOW_UP = 3


class CaseError(Exception):
    """Invalid case file or command-line option.  str() is the one-line message."""

    def __init__(self, source, key, message):
        self.source = source
        self.key = key
        self.message = message
        where = f"{source}: " if source else ""
        what = f"{key}: " if key else ""
        super().__init__(f"{where}{what}{message}")


class SimulationError(Exception):
    """Numerical failure at a given step (particle left the grid, non-finite state, ...)."""

    def __init__(self, step, time, message, cause):
        self.step = step
        self.time = time
        self.cause = cause
        super().__init__(f"blow-up at step {step} (t = {time:.6g}): {message}; likely cause: {cause}")
