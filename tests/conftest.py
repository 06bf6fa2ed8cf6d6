"""Shared fixtures.  The suite runs serially and under mpiexec -n 2 / -n 3 (scripts/test):
in-process runs use PETSc.COMM_WORLD, so the same test checks serial and parallel code paths;
tests marked `serial` spawn processes themselves and run only in the serial pass."""
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

import pytest

from hpm_petsc.petsc_env import init_petsc

PETSc = init_petsc([sys.argv[0]])
ROOT = pathlib.Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"


def pytest_collection_modifyitems(config, items):
    if PETSc.COMM_WORLD.getSize() > 1:
        skip = pytest.mark.skip(reason="spawns its own processes: serial pass only")
        for item in items:
            if "serial" in item.keywords:
                item.add_marker(skip)


@pytest.fixture
def comm():
    return PETSc.COMM_WORLD


@pytest.fixture
def shared_tmp():
    """A temporary directory that every rank sees (created by rank 0, broadcast)."""
    mpi = PETSc.COMM_WORLD.tompi4py()
    path = tempfile.mkdtemp(prefix="hpm_test_") if mpi.rank == 0 else None
    path = pathlib.Path(mpi.bcast(path))
    yield path
    mpi.Barrier()
    if mpi.rank == 0:
        shutil.rmtree(path, ignore_errors=True)


def load(case_file, **overrides):
    """Validated case from cases/NAME.yaml with option-style overrides (key path with '_')."""
    from hpm_petsc.config.loader import load_case
    return load_case(str(CASES / case_file), {k: str(v) for k, v in overrides.items()})


def run_cli(*args, np=None, timeout=600):
    """Run `python -m hpm_petsc ...` (optionally under mpiexec -n np) in a subprocess."""
    cmd = [sys.executable, "-m", "hpm_petsc", *map(str, args)]
    if np is not None:
        cmd = ["mpiexec", "-n", str(np), *cmd]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env,
                          cwd=str(ROOT))
