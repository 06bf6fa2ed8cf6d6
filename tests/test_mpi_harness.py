"""scripts/mpi_pytest.py, the harness of the mpiexec passes: a rank left inside a collective the
other ranks skipped ends the job with a line naming the test, instead of hanging the pass."""
import os
import subprocess
import sys
import time

import pytest

from conftest import MPIEXEC_ENV, ROOT

STUCK = '''
from mpi4py import MPI


def test_rank_one_waits_alone():
    if MPI.COMM_WORLD.Get_rank() == 1:
        MPI.COMM_WORLD.Barrier()  # rank 0 never joins it


def test_after():
    pass
'''

FINE = '''
from mpi4py import MPI


def test_every_rank_meets():
    assert MPI.COMM_WORLD.allreduce(1) == MPI.COMM_WORLD.Get_size()
'''


def _run(tmp_path, name, text, wait):
    (tmp_path / name).write_text(text)
    cmd = ["mpiexec", "-n", "2", sys.executable, str(ROOT / "scripts" / "mpi_pytest.py"), "-q",
           "-p", "no:cacheprovider", str(tmp_path / name)]
    t0 = time.monotonic()
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=240, cwd=str(tmp_path),
                         env=dict(os.environ, **MPIEXEC_ENV, HPM_MPI_TEST_WAIT=str(wait)))
    return res, time.monotonic() - t0


@pytest.mark.serial
def test_a_stuck_rank_aborts_the_pass_with_the_test_named(tmp_path):
    res, took = _run(tmp_path, "test_stuck.py", STUCK, 3)
    assert res.returncode != 0
    assert "waited 3 s for the other ranks to finish" in res.stderr
    assert "test_rank_one_waits_alone" in res.stderr
    assert took < 60  # not the 240 s timeout


@pytest.mark.serial
def test_ranks_that_agree_pass(tmp_path):
    res, _ = _run(tmp_path, "test_fine.py", FINE, 3)
    assert res.returncode == 0, res.stderr
    assert "1 passed" in res.stdout
