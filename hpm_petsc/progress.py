"""Progress of the time loop on rank 0 (ETA on a terminal, quiet elsewhere unless asked)."""
import os
import sys
import time

import numpy as np


# MPI launchers give each rank a pseudo-terminal of its own, whatever mpiexec writes to
LAUNCHER_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK")


def stdout_is_terminal(stream=None):
    """True when the stream reaches a terminal; under an MPI launcher the launcher's own
    stdout decides (Linux /proc; otherwise False)."""
    stream = stream or sys.stdout
    try:
        if not stream.isatty():
            return False
    except (AttributeError, ValueError):
        return False
    if any(k in os.environ for k in LAUNCHER_VARIABLES):
        try:
            target = os.readlink(f"/proc/{os.getppid()}/fd/1")
        except OSError:
            return False
        return target.startswith(("/dev/pts/", "/dev/tty"))
    return True


def _clock(seconds):
    if not np.isfinite(seconds):
        return "?"
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"
    return f"{s // 60}:{s % 60:02d}"


class Progress:
    """Progress of the time loop on rank 0.  output.progress null: on a terminal one line
    rewritten with '\\r' (step/total, t, elapsed, ETA) at most twice a second, ended by a
    newline; otherwise quiet.  true: a plain line every 10 % of a run longer than 5 s.
    false: nothing."""

    INTERVAL = 0.5  # s between live updates (and before the first)

    def __init__(self, setting, rank, steps, first, say, t_start, stream=None):
        self.stream = stream or sys.stdout
        if rank != 0 or setting is False:
            self.mode = None
        elif setting is True:
            self.mode = "lines"
        else:
            self.mode = "live" if stdout_is_terminal(self.stream) else None
        self.steps, self.first, self.say, self.t_start = steps, first, say, t_start
        self.every = max(steps // 10, 1)
        self.t_loop = time.perf_counter()
        self.shown = None  # time of the last live update
        self.width = 0

    def update(self, n, t, rows):
        if self.mode is None:
            return
        now = time.perf_counter()
        if self.mode == "lines":
            if n % self.every == 0 and now - self.t_start > 5.0:
                kin = f"  E_kin = {rows[-1]['kinetic']:.4e}" if rows else ""
                self.say(f"  step {n}/{self.steps}  t = {t:.4g}{kin}  {now - self.t_start:.1f} s")
            return
        if now - (self.shown if self.shown is not None else self.t_loop) >= self.INTERVAL:
            self._draw(n, t, now)

    def _draw(self, n, t, now):
        elapsed = now - self.t_loop
        done = n - self.first
        eta = elapsed / done * (self.steps - n) if done > 0 else float("nan")
        text = (f"  step {n}/{self.steps} ({100.0 * n / self.steps:3.0f} %)  t = {t:.4g}  "
                f"elapsed {_clock(elapsed)}  ETA {_clock(eta)}")
        self.stream.write("\r" + text + " " * max(self.width - len(text), 0))
        self.stream.flush()
        self.width = len(text)
        self.shown = now

    def finish(self, n, t):
        """End the live line (if one was shown) with the final state and a newline."""
        if self.mode == "live" and self.shown is not None:
            self._draw(n, t, time.perf_counter())
            self.stream.write("\n")
            self.stream.flush()
            self.shown = None
