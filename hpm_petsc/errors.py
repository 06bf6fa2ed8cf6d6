"""The ways a run ends early.

CaseError        bad input (case file, option, or a -restart checkpoint that is damaged or of
                 another case): one line, exit status 2.
SimulationError  a blow-up detected during time stepping: one line naming the step and the
                 likely cause, exit status 3; the output written so far is kept and closed
                 (diagnostics.h5, fields.h5, summary.json with "status": "blow-up").
Interrupted      SIGTERM or SIGINT: the step in progress is finished, a checkpoint and the
                 output so far are written (summary.json with "status": "interrupted"), one
                 line says how to resume (-restart DIR/checkpoint.h5), exit status 4.
"""

EXIT_BAD_INPUT = 2
EXIT_BLOW_UP = 3
EXIT_INTERRUPTED = 4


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


class Interrupted(Exception):
    """The run stopped on a signal after `step` of `steps`, with a checkpoint at `checkpoint`.
    str() is the one line telling how to resume."""

    def __init__(self, step, steps, time, signame, checkpoint):
        self.step = step
        self.steps = steps
        self.time = time
        self.signame = signame
        self.checkpoint = checkpoint
        super().__init__(f"interrupted by {signame} after step {step} of {steps} (t = {time:.6g}); "
                         f"to resume, run the same command with -restart {checkpoint}")
