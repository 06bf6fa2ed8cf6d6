"""Run pytest on every MPI rank; only rank 0 prints.  Exit status is the max over ranks."""
import os
import sys

rank = int(os.environ.get("OMPI_COMM_WORLD_RANK", os.environ.get("PMI_RANK", "0")))
if rank != 0:
    sys.stdout = open(os.devnull, "w")

import pytest  # noqa: E402

code = int(pytest.main(sys.argv[1:]))
from mpi4py import MPI  # noqa: E402

code = MPI.COMM_WORLD.allreduce(code, op=MPI.MAX)
sys.stdout.flush()
sys.exit(code)
