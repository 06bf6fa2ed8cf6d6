"""Run pytest on every MPI rank; only rank 0 prints.  Exit status is the max over ranks.

After each test every rank meets the others in a nonblocking barrier.  A rank that waits there
longer than HPM_MPI_TEST_WAIT seconds (default 300) says which test the others did not finish
and aborts the job: a rank left inside a collective that the other ranks skipped (a failed
assertion on one rank only, a rank-dependent code path) would otherwise hang the whole pass
until the harness's timeout.
"""
import os
import sys
import time

rank = int(os.environ.get("OMPI_COMM_WORLD_RANK", os.environ.get("PMI_RANK", "0")))
if rank != 0:
    sys.stdout = open(os.devnull, "w")

import pytest  # noqa: E402


class RankWatch:
    """The per-test meeting of the ranks (pytest plugin)."""

    def __init__(self, limit):
        from mpi4py import MPI
        self.comm = MPI.COMM_WORLD
        self.limit = limit

    def pytest_runtest_logfinish(self, nodeid, location):
        if self.comm.Get_size() == 1:
            return
        req = self.comm.Ibarrier()
        t0, pause = time.monotonic(), 1e-4
        while not req.Test():
            if time.monotonic() - t0 > self.limit:
                sys.stderr.write(f"mpi_pytest: rank {self.comm.Get_rank()} waited "
                                 f"{self.limit:g} s for the other ranks to finish {nodeid}: "
                                 f"one is stuck; aborting the job\n")
                sys.stderr.flush()
                self.comm.Abort(1)
            time.sleep(pause)
            pause = min(2.0 * pause, 0.05)


code = int(pytest.main(sys.argv[1:],
                       plugins=[RankWatch(float(os.environ.get("HPM_MPI_TEST_WAIT", "300")))]))
from mpi4py import MPI  # noqa: E402

code = MPI.COMM_WORLD.allreduce(code, op=MPI.MAX)
sys.stdout.flush()
sys.exit(code)
