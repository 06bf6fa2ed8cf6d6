"""Shared fixtures.  The suite runs serially and under mpiexec -n 2 / -n 3 (scripts/test):
in-process runs use PETSc.COMM_WORLD, so the same test checks serial and parallel code paths;
tests marked `serial` spawn processes themselves (or are long and need running once) and run
only in the serial pass; `parallel_only` tests compare COMM_WORLD with COMM_SELF and run only
in the mpiexec passes.  Heavy in-process physics checks are marked `mpi_passes` (they run in
the mpiexec -n 2 and -n 3 passes, not the serial one) or `once_at_two` (long runs needed once:
the -n 2 pass only), which keeps the serial pass short without dropping an assertion.  cli_in_process runs the command line in this process (no interpreter
start-up: most CLI checks use it), run_cli in a fresh one."""
import contextlib
import io
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import types

import pytest

from hpm_petsc.petsc_env import init_petsc

# A process started without mpiexec is an OpenMPI singleton, which by default forks a helper
# daemon (orted) in MPI_Init in case it spawns processes; none of ours does.  Without it this
# process and every `python -m hpm_petsc` the tests start begin ~0.3 s sooner (the variable
# is inherited; ranks under mpiexec are not singletons and ignore it).
os.environ.setdefault("OMPI_MCA_ess_singleton_isolated", "1")
PETSc = init_petsc([sys.argv[0]])
ROOT = pathlib.Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"


def pytest_collection_modifyitems(config, items):
    size = PETSc.COMM_WORLD.getSize()
    skips = {
        "serial": (size > 1, "spawns its own processes: serial pass only"),
        "mpi_passes": (size == 1, "heavy in-process check: run in the mpiexec passes of "
                                  "scripts/test"),
        "once_at_two": (size != 2, "long in-process run needed once: the mpiexec -n 2 pass "
                                   "of scripts/test"),
    }
    for item in items:
        for name, (skip, why) in skips.items():
            if skip and name in item.keywords:
                item.add_marker(pytest.mark.skip(reason=why))


@pytest.fixture
def comm():
    return PETSc.COMM_WORLD


def _shared_dir():
    """A temporary directory that every rank sees (created by rank 0, broadcast), removed
    after the fixture's scope."""
    mpi = PETSc.COMM_WORLD.tompi4py()
    path = tempfile.mkdtemp(prefix="hpm_test_") if mpi.rank == 0 else None
    path = pathlib.Path(mpi.bcast(path))
    yield path
    mpi.Barrier()
    if mpi.rank == 0:
        shutil.rmtree(path, ignore_errors=True)


@pytest.fixture
def shared_tmp():
    """A temporary directory that every rank sees (created by rank 0, broadcast)."""
    yield from _shared_dir()


@pytest.fixture(scope="module")
def shared_module_tmp():
    """shared_tmp for module-scoped fixtures (one run shared by several tests)."""
    yield from _shared_dir()


def load(case_file, **overrides):
    """Validated case from cases/NAME.yaml with option-style overrides (key path with '_')."""
    from hpm_petsc.config.loader import load_case
    return load_case(str(CASES / case_file), {k: str(v) for k, v in overrides.items()})


# for the mpiexec runs the tests start: root allowed, more ranks than cores, and ranks that
# yield the core while they wait in MPI (OpenMPI does so by itself only when it knows the node
# is oversubscribed; on a machine shared with other work, busy-waiting ranks slow each other)
MPIEXEC_ENV = dict(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
                   OMPI_MCA_rmaps_base_oversubscribe="1", OMPI_MCA_mpi_yield_when_idle="1")


def run_cli(*args, np=None, timeout=600):
    """Run `python -m hpm_petsc ...` (optionally under mpiexec -n np) in a subprocess."""
    cmd = [sys.executable, "-m", "hpm_petsc", *map(str, args)]
    if np is not None:
        cmd = ["mpiexec", "-n", str(np), *cmd]
    env = dict(os.environ, **MPIEXEC_ENV)
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env,
                          cwd=str(ROOT))


@contextlib.contextmanager
def petsc_options(argv):
    """Put the -name value pairs of argv in PETSc's options database for the block (as
    petsc4py.init(argv) does in a fresh process), then remove them again."""
    opts = PETSc.Options()
    from hpm_petsc.cli import _argv_options  # how the CLI reads -name value pairs
    given = {k: v for k, v in _argv_options(list(argv)).items() if k != "help"}
    added = [k for k in given if not opts.hasName(k)]  # (-help: PETSc would print its own)
    for k in added:
        opts.setValue(k, given[k] if given[k] != "" else None)
    try:
        yield
    finally:
        for k in added:
            opts.delValue(k)


def cli_in_process(*args):
    """hpm_petsc.cli.main(["hpm_petsc", *args]) in this process (PETSc is already initialised:
    the options of args go to PETSc's database for the call, as in a fresh process).  Returns
    (returncode, stdout, stderr) like run_cli; stdout/stderr are rank 0's (empty elsewhere)."""
    from hpm_petsc import cli
    argv = ["hpm_petsc", *map(str, args)]
    out, err = io.StringIO(), io.StringIO()
    with petsc_options(argv[1:]), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        code = cli.main(argv)
    PETSc.COMM_WORLD.tompi4py().Barrier()  # rank 0 has written its files
    return types.SimpleNamespace(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


# An in-process COMM_WORLD-vs-COMM_SELF comparison at one rank compares a code path with itself:
# such tests run in the mpiexec -n 2 / -n 3 passes of scripts/test only.
parallel_only = pytest.mark.skipif(
    PETSc.COMM_WORLD.getSize() == 1,
    reason="COMM_WORLD vs COMM_SELF at one rank is a run compared with itself (mpiexec passes)")
