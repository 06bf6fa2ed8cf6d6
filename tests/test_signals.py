"""SIGTERM / SIGINT / SIGUSR1 during a run (issue 10, item 4 and acceptance 5), and the
progress line (item 5).

A signal ends the run after the step in progress on every rank (the handler only sets a flag;
all ranks agree on it after each step): checkpoint.h5, the output so far (summary.json with
"status": "interrupted", particles_final.h5, diagnostics.h5 closed), one line saying how to
resume, exit status 4.  Resuming with the printed -restart gives the particles of the
uninterrupted run bitwise.

Under mpiexec (OpenMPI 4.1) a SIGTERM or SIGINT sent to mpiexec itself reaches every rank as
SIGTERM `odls_base_sigkill_timeout` seconds later (default 1), and the ranks are killed
outright as long again after that; mpiexec then exits with its own status 1 whatever the
ranks return: orterun's handler for SIGTERM/SIGINT/SIGHUP (orte/mca/ess/hnp/ess_hnp_module.c,
clean_abort) sets the exit status to ORTE_ERROR_DEFAULT_EXIT_CODE = 1 before it kills the job,
and the first non-zero status sticks (ORTE_UPDATE_EXIT_STATUS); SIGTERM cannot be added to
`ess_base_forward_signals` (ess_base_frame.c: "cannot-forward").  SIGUSR1, which mpiexec does
forward, gives mpiexec the ranks' status 4, as does a signal sent to the ranks themselves.

Real processes (serial pass): SIGTERM to mpiexec -n 2 (its status 1, checkpoint, the resumed
run equal to the uninterrupted one bit for bit), SIGUSR1 to mpiexec -n 2 (status 4), SIGINT to
a serial run on a pseudo-terminal (the live progress line, then status 4; resumed in
process).  In process, in every pass of scripts/test: one rank (one of 2 or 3 in the mpiexec
passes) signals itself at a random step; every rank stops after that step and the resumed run
is bit-identical — the agreement that lets a signal reach only some ranks (a `kill` of one
rank: mpiexec then returns the ranks' 4, as after SIGUSR1).
"""
import json
import os
import pty
import random
import re
import select
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
from conftest import CASES, MPIEXEC_ENV, ROOT, PETSc, cli_in_process, load, run_cli

import hpm_petsc.run
from hpm_petsc.errors import Interrupted
from hpm_petsc.interrupt import StopRequests
from hpm_petsc.io.checkpoint import open_checkpoint
from hpm_petsc.io.state import read_particles
from hpm_petsc.progress import Progress
from hpm_petsc.run import run_case

CASE = CASES / "conveyor_belt_small.yaml"
# heating on throughout; one field time, t = 0.2 (step 20): its particles_t0.2.h5 tells that
# the time loop has begun
OPTS = ["-heating_Q0", "5", "-heating_period", "40", "-output_plots", "false",
        "-output_field_times", "[0.2]"]
ENV = MPIEXEC_ENV
LONG = 20000   # steps of the run that is interrupted (it never gets far)
MORE = 40      # steps the resumed run goes past the interruption (the heating is on: any
               # state not restored exactly shows in the particles at once)
KEYS = ("X", "V", "theta", "mass", "gid")


def _start(out, ranks=None, env=None):
    cmd = [sys.executable, "-m", "hpm_petsc", str(CASE), *OPTS, "-time_steps", str(LONG),
           "-output_dir", str(out)]
    if ranks is not None:
        cmd = ["mpiexec", "-n", str(ranks), *cmd]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, **ENV, **(env or {})), cwd=str(ROOT))


def _wait_until_stepping(proc, out):
    """particles_t0.2.h5 is written at the field time t = 0.2 (step 20), inside the time loop,
    where the handlers are in place (particles_initial.h5 comes before them: a signal in
    between would end the run by the default action); then a random moment."""
    t0 = time.time()
    while not (out / "particles_t0.2.h5").exists():
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < 300, "the run did not start"
        time.sleep(0.02)
    time.sleep(random.uniform(0.0, 0.3))
    assert proc.poll() is None, "the run ended before the signal: make LONG longer"


def _ranks_of(pid):
    """The hpm_petsc processes mpiexec started (its children)."""
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as fh:
                ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
            with open(f"/proc/{d}/cmdline", "rb") as fh:
                cmdline = fh.read()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == pid and b"hpm_petsc" in cmdline:
            out.append(int(d))
    return sorted(out)


def _stop(proc):
    """After a failed check: end the run (its ranks too) so that no process outlives the test."""
    if proc.poll() is not None:
        return
    for pid in _ranks_of(proc.pid) + [proc.pid]:
        try:
            os.kill(pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    try:
        proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        for pid in _ranks_of(proc.pid) + [proc.pid]:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        proc.communicate()


def _interrupted(proc, out, signame):
    """Checks on the output of an interrupted run; returns (steps done, the -restart path)."""
    stdout, stderr = proc.communicate(timeout=120)
    return _check_interrupted(stdout + stderr, stderr, out, signame)


def _check_interrupted(text, stderr, out, signame):
    """text: all the run printed, stderr: where the one line on the interruption is."""
    assert "Traceback" not in text
    lines = [ln.strip() for ln in stderr.splitlines() if "-restart" in ln]
    assert len(lines) == 1, stderr
    assert lines[0].startswith(f"hpm_petsc: interrupted by {signame} after step ")
    restart = re.search(r"-restart (\S+)$", lines[0]).group(1)
    assert restart == str(out / "checkpoint.h5") and (out / "checkpoint.h5").exists()
    assert not (out / "checkpoint.h5.tmp").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["interrupted"]["signal"] == signame
    k = summary["steps"]
    assert 0 < k < LONG and f"after step {k} of {LONG}" in lines[0]
    with h5py.File(out / "diagnostics.h5", "r") as fh:  # closed properly: readable
        assert fh.attrs["status"] == "interrupted" and int(fh.attrs["steps_done"]) == k
        assert fh["step"][-1] == k
    final = read_particles(out / "particles_final.h5")
    assert final["attrs"]["step"] == k
    with h5py.File(restart, "r") as fh:
        assert int(fh.attrs["step"]) == k
    return k, restart


def _same_particles(a_path, b_path, step):
    a, b = read_particles(a_path), read_particles(b_path)
    assert a["attrs"]["step"] == b["attrs"]["step"] == step
    for key in KEYS:
        assert np.array_equal(a[key], b[key]), key


def _resume_matches(tmp_path, out, restart, k, ranks):
    """Resume to k + MORE with the printed -restart; the same as k + MORE steps straight.
    ranks None: a serial run, resumed (and the straight run made) in this process."""
    total = k + MORE
    args = [CASE, *OPTS, "-time_steps", total]
    straight = tmp_path / "straight"
    if ranks is None:
        res = cli_in_process(*args, "-output_dir", out, "-restart", restart)
        ref = cli_in_process(*args, "-output_dir", straight)
    else:
        res = run_cli(*args, "-output_dir", out, "-restart", restart, np=ranks)
        ref = run_cli(*args, "-output_dir", straight, np=ranks)
    assert res.returncode == 0, res.stderr
    assert f"resuming at step {k} from {restart}" in res.stdout
    assert ref.returncode == 0, ref.stderr
    _same_particles(straight / "particles_final.h5", out / "particles_final.h5", total)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["restart"]["step"] == k


@pytest.mark.serial
def test_sigterm_to_mpiexec_checkpoints_and_resumes(tmp_path):
    """Acceptance 5: SIGTERM to `mpiexec -n 2` at a random step: checkpoint and output written
    (the ranks have odls_base_sigkill_timeout after the SIGTERM reaches them: 3 s here, as the
    README advises raising it; OpenMPI's default 1 s was too short once, on a machine loaded
    by other work), mpiexec's own status 1 (OpenMPI: see the module docstring), and the
    resumed run equal to the uninterrupted one bit for bit."""
    out = tmp_path / "run"
    proc = _start(out, ranks=2, env={"OMPI_MCA_odls_base_sigkill_timeout": "3"})
    try:
        _wait_until_stepping(proc, out)
        proc.send_signal(signal.SIGTERM)
        k, restart = _interrupted(proc, out, "SIGTERM")
    finally:
        _stop(proc)
    assert proc.returncode == 1  # OpenMPI 4.1's status after a SIGTERM to mpiexec
    _resume_matches(tmp_path, out, restart, k, 2)


@pytest.mark.serial
def test_sigusr1_to_mpiexec_exits_4(tmp_path):
    """SIGUSR1 to `mpiexec -n 2`: forwarded to every rank at once, so the run stops as on
    SIGTERM and mpiexec exits with the ranks' distinct status 4 (the resumed run is checked
    above and in process)."""
    out = tmp_path / "run"
    proc = _start(out, ranks=2)
    try:
        _wait_until_stepping(proc, out)
        proc.send_signal(signal.SIGUSR1)
        _interrupted(proc, out, "SIGUSR1")
    finally:
        _stop(proc)
    assert proc.returncode == 4


def _read_until(master, proc, needle, timeout=300):
    """Read the pseudo-terminal until `needle` has come (or the process ended)."""
    text, deadline = b"", time.time() + timeout
    while needle not in text:
        assert proc.poll() is None, text.decode(errors="replace")
        assert time.time() < deadline, text.decode(errors="replace")
        if select.select([master], [], [], 0.1)[0]:
            text += os.read(master, 4096)
    return text


def _read_to_end(master):
    text = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the terminal closed
            return text
        if not chunk:
            return text
        text += chunk


@pytest.mark.serial
def test_ctrl_c_on_a_terminal(tmp_path):
    """A serial run on a pseudo-terminal: the live progress line (rewritten with '\\r':
    step/total, ETA) until SIGINT (Ctrl-C) at a random step after its first update; then the
    line is ended at the step reached, one line says how to resume, status 4, the output of
    an interrupted run; resumed (in process) bit-identical to the uninterrupted run."""
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "hpm_petsc", str(CASE), *OPTS, "-time_steps", str(LONG),
           "-output_dir", str(out)]
    master, slave = pty.openpty()
    proc = subprocess.Popen(cmd, stdout=slave, stderr=slave, env=dict(os.environ, **ENV),
                            cwd=str(ROOT))
    os.close(slave)
    try:
        text = _read_until(master, proc, b"\r  step ")  # the first update, 0.5 s into the loop
        time.sleep(random.uniform(0.0, 0.3))
        proc.send_signal(signal.SIGINT)
        text += _read_to_end(master)
        assert proc.wait(timeout=120) == 4
    finally:
        _stop(proc)
        os.close(master)
    text = text.decode().replace("\r\n", "\n")  # the terminal's newlines
    assert re.search(rf"\r  step \d+/{LONG} .*ETA", text), text
    k, restart = _check_interrupted(text, text, out, "SIGINT")
    assert f"step {k}/{LONG}" in text  # the live line ended at the step reached
    assert "hpm_petsc: done" not in text
    _resume_matches(tmp_path, out, restart, k, None)


class _SignalAtStep(StopRequests):
    """StopRequests whose agreement after step `at` is preceded by a real signal that rank
    `rank` sends itself (the handler notes it; the other ranks learn it by the allreduce)."""
    at = rank = None
    signum = signal.SIGTERM

    def __init__(self, mpi):
        super().__init__(mpi)
        self.calls = 0

    def agreed(self):
        self.calls += 1
        if self.calls == self.at and self.mpi.rank == self.rank:
            os.kill(os.getpid(), self.signum)
            deadline = time.time() + 30
            while not self.got and time.time() < deadline:  # the handler runs in this thread
                time.sleep(0.001)
            assert self.got == self.signum
        return super().agreed()


def test_signal_to_one_rank_at_a_random_step_in_process(shared_tmp, monkeypatch):
    """In process on COMM_WORLD (1, 2, 3 ranks): a SIGTERM to one random rank at a random step
    k stops every rank after step k (Interrupted on each, checkpoint at k, summary
    "interrupted"); the run resumed from the checkpoint to k + MORE is bit-identical to k +
    MORE steps straight."""
    comm = PETSc.COMM_WORLD
    mpi = comm.tompi4py()
    k, who = mpi.bcast((random.randint(3, 60), random.randrange(mpi.size)) if mpi.rank == 0
                       else None)
    monkeypatch.setattr(_SignalAtStep, "at", k)
    monkeypatch.setattr(_SignalAtStep, "rank", who)
    monkeypatch.setattr(hpm_petsc.run, "StopRequests", _SignalAtStep)
    kw = dict(heating_Q0=5.0, heating_period=40.0, output_plots="false",
              output_progress="false", output_field_times="[]")
    dirs = {name: shared_tmp / name for name in ("run", "straight")}
    if mpi.rank == 0:
        for d in dirs.values():
            d.mkdir()
    mpi.Barrier()
    quiet = dict(say=lambda *a: None)
    with pytest.raises(Interrupted) as info:
        run_case(load("conveyor_belt_small.yaml", **dict(kw, time_steps=LONG)), dirs["run"],
                 comm, **quiet)
    assert info.value.step == k and info.value.signame == "SIGTERM"
    assert mpi.allgather(info.value.step) == [k] * mpi.size  # every rank after the same step
    ck_path = dirs["run"] / "checkpoint.h5"
    assert str(info.value.checkpoint) == str(ck_path)
    summary = json.loads((dirs["run"] / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["steps"] == k
    monkeypatch.setattr(hpm_petsc.run, "StopRequests", StopRequests)
    case = load("conveyor_belt_small.yaml", **dict(kw, time_steps=k + MORE))
    ck = open_checkpoint(ck_path, case, comm)
    assert ck.step == k and ck.ranks == mpi.size
    resumed = run_case(case, dirs["run"], comm, restart=ck, **quiet)
    assert resumed["steps"] == k + MORE and resumed["restart"]["step"] == k
    run_case(case, dirs["straight"], comm, **quiet)
    mpi.Barrier()
    _same_particles(dirs["straight"] / "particles_final.h5", dirs["run"] / "particles_final.h5",
                    k + MORE)
    mpi.Barrier()


class _Terminal:
    def __init__(self, tty):
        self.tty, self.text = tty, ""

    def isatty(self):
        return self.tty

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def test_progress_modes(monkeypatch):
    """null: a live '\\r' line on a terminal (at most two updates a second, ended by a newline),
    quiet otherwise; true: plain lines; false and ranks > 0: nothing."""
    for var in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"):
        monkeypatch.delenv(var, raising=False)
    said = []
    term = _Terminal(True)
    p = Progress(None, 0, 1000, 0, said.append, time.perf_counter(), stream=term)
    assert p.mode == "live"
    p.t_loop -= 1.0  # a second into the loop
    for n in range(1, 101):
        p.update(n, 0.01 * n, [])
    p.finish(100, 1.0)
    assert term.text.count("\r") == 2 and term.text.endswith("\n")  # one update + the final one
    assert "step 100/1000" in term.text and "ETA" in term.text and not said
    assert Progress(None, 0, 10, 0, said.append, 0.0, stream=_Terminal(False)).mode is None
    assert Progress(True, 0, 10, 0, said.append, 0.0, stream=_Terminal(True)).mode == "lines"
    assert Progress(False, 0, 10, 0, said.append, 0.0, stream=_Terminal(True)).mode is None
    assert Progress(None, 1, 10, 0, said.append, 0.0, stream=_Terminal(True)).mode is None


def test_no_progress_line_when_piped(shared_tmp, monkeypatch):
    """Not on a terminal (here: cli.main in this process, stdout a StringIO, as when piped)
    the run prints no progress line, even with updates allowed at every step, so that a
    terminal would get one per step (the terminal: test_ctrl_c_on_a_terminal)."""
    monkeypatch.setattr(Progress, "INTERVAL", 0.0)
    piped = cli_in_process(CASE, "-time_steps", 30, "-output_plots", "false",
                           "-output_dir", shared_tmp / "pipe")
    assert piped.returncode == 0, piped.stderr
    assert "\r" not in piped.stdout and "ETA" not in piped.stdout
    assert ("hpm_petsc: done" in piped.stdout) == (PETSc.COMM_WORLD.getRank() == 0)
