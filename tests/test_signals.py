"""SIGTERM / SIGINT during a run (issue 10, item 4), and the progress line (item 5).

A signal ends the run after the step in progress on every rank (the handler only sets a flag;
all ranks agree on it after each step): checkpoint.h5, the output so far (summary.json with
"status": "interrupted", particles_final.h5, diagnostics.h5 closed), one line saying how to
resume, exit status 4.  Resuming with the printed -restart gives the particles of the
uninterrupted run bitwise.

Under mpiexec (OpenMPI 4.1) a SIGTERM or SIGINT sent to mpiexec itself reaches every rank as
SIGTERM `odls_base_sigkill_timeout` seconds later (default 1), and the ranks are killed
outright as long again after that; mpiexec then exits with its own status (1), not the
ranks'.  One test signals mpiexec (timeout 3 s: margin on a loaded machine), another one rank
only (as a batch system may, or a signal that reaches only some ranks): then mpiexec exits with
the ranks' status 4.

The interrupted runs are long (heating on throughout, T = 40); each resumed run goes 120 steps
past the interruption and is compared with a straight run of as many steps.
"""
import json
import os
import pty
import random
import re
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
from conftest import CASES, ROOT, run_cli

from hpm_petsc.io.state import read_particles
from hpm_petsc.progress import Progress

CASE = CASES / "conveyor_belt_small.yaml"
OPTS = ["-heating_Q0", "5", "-heating_period", "40", "-output_plots", "false"]
ENV = dict(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1")
LONG = 20000   # steps of the run that is interrupted (it never gets far)
MORE = 120     # steps the resumed run goes past the interruption


def _start(out, ranks=None, env=None):
    cmd = [sys.executable, "-m", "hpm_petsc", str(CASE), *OPTS, "-time_steps", str(LONG),
           "-output_dir", str(out)]
    if ranks is not None:
        cmd = ["mpiexec", "-n", str(ranks), *cmd]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, **ENV, **(env or {})), cwd=str(ROOT))


def _wait_until_stepping(proc, out):
    """particles_initial.h5 is written just before the time loop; then a random moment."""
    t0 = time.time()
    while not (out / "particles_initial.h5").exists():
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < 300, "the run did not start"
        time.sleep(0.05)
    time.sleep(random.uniform(0.3, 0.8))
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
    assert "Traceback" not in stdout + stderr
    lines = [ln for ln in stderr.splitlines() if "-restart" in ln]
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


def _resume_matches(tmp_path, out, restart, k, ranks):
    """Resume to k + MORE with the printed -restart; the same as k + MORE steps straight."""
    total = k + MORE
    res = run_cli(CASE, *OPTS, "-time_steps", total, "-output_dir", out, "-restart", restart,
                  np=ranks)
    assert res.returncode == 0, res.stderr
    assert f"resuming at step {k} from {restart}" in res.stdout
    straight = tmp_path / "straight"
    ref = run_cli(CASE, *OPTS, "-time_steps", total, "-output_dir", straight, np=ranks)
    assert ref.returncode == 0, ref.stderr
    a = read_particles(straight / "particles_final.h5")
    b = read_particles(out / "particles_final.h5")
    assert b["attrs"]["step"] == total
    for key in ("X", "V", "theta", "mass", "gid"):
        assert np.array_equal(a[key], b[key]), key
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["restart"]["step"] == k


@pytest.mark.serial
def test_sigterm_to_mpiexec_checkpoints_and_resumes(tmp_path):
    out = tmp_path / "run"
    proc = _start(out, ranks=2, env=dict(OMPI_MCA_odls_base_sigkill_timeout="3"))
    try:
        _wait_until_stepping(proc, out)
        proc.send_signal(signal.SIGTERM)
        k, restart = _interrupted(proc, out, "SIGTERM")
    finally:
        _stop(proc)
    assert proc.returncode != 0  # mpiexec's own status once it was signalled (OpenMPI: 1)
    _resume_matches(tmp_path, out, restart, k, 2)


@pytest.mark.serial
def test_sigterm_to_one_rank_stops_every_rank_with_status_4(tmp_path):
    out = tmp_path / "run"
    proc = _start(out, ranks=2)
    try:
        _wait_until_stepping(proc, out)
        ranks = _ranks_of(proc.pid)
        assert len(ranks) == 2, ranks
        os.kill(random.choice(ranks), signal.SIGTERM)  # the other learns it by the allreduce
        k, restart = _interrupted(proc, out, "SIGTERM")
    finally:
        _stop(proc)
    assert proc.returncode == 4
    _resume_matches(tmp_path, out, restart, k, 2)


@pytest.mark.serial
def test_sigint_serial_run(tmp_path):
    out = tmp_path / "run"
    proc = _start(out)
    try:
        _wait_until_stepping(proc, out)
        proc.send_signal(signal.SIGINT)
        k, restart = _interrupted(proc, out, "SIGINT")
    finally:
        _stop(proc)
    assert proc.returncode == 4
    _resume_matches(tmp_path, out, restart, k, None)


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


@pytest.mark.serial
def test_live_progress_on_a_terminal_only(tmp_path):
    """On a pseudo-terminal the run rewrites one line with '\\r'; piped, it prints none."""
    cmd = [sys.executable, "-m", "hpm_petsc", str(CASE), "-time_steps", "600", "-output_plots",
           "false", "-output_dir", str(tmp_path / "tty")]
    master, slave = pty.openpty()
    proc = subprocess.Popen(cmd, stdout=slave, stderr=slave, env=dict(os.environ, **ENV),
                            cwd=str(ROOT))
    os.close(slave)
    text = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the terminal closed
            break
        if not chunk:
            break
        text += chunk
    os.close(master)
    assert proc.wait(timeout=300) == 0
    text = text.decode()
    assert re.search(r"\r  step \d+/600 .*ETA", text), text
    assert "step 600/600" in text and "hpm_petsc: done" in text
    piped = run_cli(CASE, "-time_steps", 600, "-output_plots", "false",
                    "-output_dir", tmp_path / "pipe")
    assert piped.returncode == 0 and "\r" not in piped.stdout and "ETA" not in piped.stdout
