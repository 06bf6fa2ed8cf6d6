"""SIGTERM / SIGINT / SIGUSR1 during a run, agreed on by every rank (run.py checkpoints and
exits 4).  SIGUSR1 is there for OpenMPI's mpiexec: it forwards SIGUSR1 to the ranks and then
exits with their status 4, whereas a SIGTERM to mpiexec makes it exit 1 whatever the ranks do
(README, "SIGTERM or SIGINT")."""
import os
import signal

from mpi4py import MPI


class StopRequests:
    """SIGTERM / SIGINT / SIGUSR1 during a run: the handler only notes the signal; every rank
    learns of it at the agreement after each step (an allreduce), so all ranks stop after the
    same step even when the signal reached only some of them.  The same signal a second time
    acts as if there were no handler (a second Ctrl-C ends the process at once)."""

    SIGNALS = ("SIGTERM", "SIGINT", "SIGUSR1")

    def __init__(self, mpi):
        self.mpi = mpi
        self.got = 0
        self._previous = {}

    def _handle(self, signum, frame):
        if self.got == signum:
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        self.got = self.got or signum

    def __enter__(self):
        for name in self.SIGNALS:
            sig = getattr(signal, name)
            try:
                self._previous[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread: signals keep their handlers
                pass
        return self

    def __exit__(self, *exc):
        for sig, previous in self._previous.items():
            signal.signal(sig, previous if previous is not None else signal.SIG_DFL)
        self._previous = {}
        return False

    def agreed(self):
        """Collective: the signal some rank received (0: none)."""
        return self.mpi.allreduce(self.got, op=MPI.MAX)
