"""Checkpoint and restart (issue 10, item 3): the small conveyor belt with heating (Q0 = 5,
T = 4: active over the whole run) and smoothing on, 200 steps straight against 100 steps with a
checkpoint at step 100 and a restart for the remaining 100.

At the same rank count the final particles are bit-identical (1 and 2 ranks); across 1 → 2 and
2 → 1 ranks they agree to 1e-10; a checkpoint of another case or a damaged file is refused with
status 2 and one line naming the file.  The in-process test runs under mpiexec -n 2 / -n 3 too
(scripts/test) and also covers a checkpoint taken in the middle of a run."""
import json
import pathlib
import shutil

import h5py
import numpy as np
import pytest
from conftest import CASES, PETSc, load, run_cli

from hpm_petsc.errors import CaseError
from hpm_petsc.io.checkpoint import open_checkpoint
from hpm_petsc.io.diagnostics import read_diagnostics
from hpm_petsc.io.state import read_particles
from hpm_petsc.run import run_case

CASE = CASES / "conveyor_belt_small.yaml"
HEAT = ["-heating_Q0", "5", "-heating_period", "4", "-output_plots", "false"]
KEYS = ("X", "V", "theta", "mass", "gid")


def _ok(res):
    assert res.returncode == 0, res.stderr
    return res


@pytest.fixture(scope="module")
def belt(tmp_path_factory):
    """Straight 200-step runs and 100-step runs with a checkpoint at 1 and 2 ranks."""
    root = tmp_path_factory.mktemp("belt")
    for n in (1, 2):
        _ok(run_cli(CASE, *HEAT, "-time_steps", 200, "-output_dir", root / f"straight{n}", np=n))
        _ok(run_cli(CASE, *HEAT, "-time_steps", 100, "-output_checkpoint_every", 100,
                    "-output_dir", root / f"first{n}", np=n))
    return root


def _resume(belt, written, ranks, name):
    """Copy the first half's output dir and continue it there to step 200."""
    out = belt / name
    if not out.exists():
        shutil.copytree(belt / f"first{written}", out)
        res = _ok(run_cli(CASE, *HEAT, "-time_steps", 200, "-output_dir", out,
                          "-restart", out / "checkpoint.h5", np=ranks))
        assert f"resuming at step 100 from {out / 'checkpoint.h5'}" in res.stdout
    return out


@pytest.mark.serial
@pytest.mark.parametrize("ranks", [1, 2])
def test_restart_is_bit_identical(belt, ranks):
    out = _resume(belt, ranks, ranks, f"resumed{ranks}")
    a = read_particles(belt / f"straight{ranks}" / "particles_final.h5")
    b = read_particles(out / "particles_final.h5")
    assert b["attrs"]["step"] == 200 and b["attrs"]["time"] == a["attrs"]["time"]
    for k in KEYS:
        assert np.array_equal(a[k], b[k]), k
    # the heating was on and moved the fluid: the comparison is not of a resting state
    assert np.abs(a["V"]).max() > 1e-3
    # the diagnostics continue the series: the same 21 records as the straight run, bitwise
    da = read_diagnostics(belt / f"straight{ranks}" / "diagnostics.h5")
    db = read_diagnostics(out / "diagnostics.h5")
    for k in ("time", "step", "kinetic", "total", "max_speed"):
        assert np.array_equal(da[k], db[k]), k
    sa = json.loads((belt / f"straight{ranks}" / "summary.json").read_text())
    sb = json.loads((out / "summary.json").read_text())
    assert sb["status"] == "ok" and sb["steps"] == 200 and sb["restart"]["step"] == 100
    for k in ("energy_rel_error_max", "kinetic_energy_max", "mass_final", "migrated_particles"):
        assert sa[k] == sb[k], k


@pytest.mark.serial
@pytest.mark.parametrize("written, ranks", [(1, 2), (2, 1)])
def test_restart_at_another_rank_count(belt, written, ranks):
    """The particles are read in rank-0-first chunks and migrated: round-off agreement."""
    out = _resume(belt, written, ranks, f"resumed{written}to{ranks}")
    a = read_particles(belt / f"straight{written}" / "particles_final.h5")
    b = read_particles(out / "particles_final.h5")
    assert np.array_equal(a["gid"], b["gid"]) and np.array_equal(a["mass"], b["mass"])
    for k in ("X", "V", "theta"):
        rel = np.abs(a[k] - b[k]).max() / np.abs(a[k]).max()
        assert rel < 1e-10, (k, rel)
    assert json.loads((out / "summary.json").read_text())["restart"]["ranks_written"] == written


def _refused(res, needle, mpiexec=False):
    """Status 2, one line naming the file, no traceback (under mpiexec: one line of ours, from
    rank 0, next to mpiexec's own notice about the exit status)."""
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()
             and (not mpiexec or ln.startswith("hpm_petsc"))]
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("hpm_petsc: error: ") and needle in lines[0], lines[0]
    return lines[0]


@pytest.mark.serial
def test_foreign_and_damaged_checkpoints_are_refused(belt, tmp_path):
    good = belt / "first1" / "checkpoint.h5"
    col = tmp_path / "column"
    _ok(run_cli(CASES / "hydrostatic_column.yaml", "-time_steps", 20,
                "-output_checkpoint_every", 10, "-output_plots", "false", "-output_dir", col))
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(good.read_bytes()[:good.stat().st_size // 2])
    text = tmp_path / "text.h5"
    text.write_text("not a checkpoint\n")
    no_field = tmp_path / "no_field.h5"
    shutil.copy(good, no_field)
    with h5py.File(no_field, "a") as fh:
        del fh["grid/pi_smooth"]
    cases = [(col / "checkpoint.h5", "checkpoint of another case"),
             (truncated, "truncated"), (text, "not a readable HDF5 checkpoint"),
             (no_field, "missing grid/pi_smooth"), (tmp_path / "none.h5", "no such checkpoint")]
    for path, needle in cases:
        out = tmp_path / f"out_{path.stem}"
        res = run_cli(CASE, *HEAT, "-time_steps", 200, "-output_dir", out, "-restart", path)
        line = _refused(res, needle)
        assert str(path) in line
        assert not out.exists() or not any(out.iterdir())  # nothing written
    # the same case with another parameter, at 2 ranks: every rank refuses, one line
    res = run_cli(CASE, *HEAT, "-heating_Q0", "4", "-time_steps", 200, "-output_dir",
                  tmp_path / "q4", "-restart", good, np=2)
    assert "heating.Q0" in _refused(res, "checkpoint of another case", mpiexec=True)
    # time.steps is the total: not beyond the checkpoint's step → refused
    res = run_cli(CASE, *HEAT, "-time_steps", 100, "-output_dir", tmp_path / "short",
                  "-restart", good)
    _refused(res, "time.steps")


def test_open_checkpoint_checks_the_case(belt_in_process):
    """In process (every rank): output.* and time.steps may differ, nothing else."""
    comm = PETSc.COMM_WORLD
    path, kw = belt_in_process
    ck = open_checkpoint(path, load("conveyor_belt_small.yaml", **dict(kw, time_steps=999,
                                                                       output_every=7)), comm)
    assert ck.step == 40 and ck.replay  # taken inside the run's last step
    with pytest.raises(CaseError) as info:
        open_checkpoint(path, load("conveyor_belt_small.yaml", **dict(kw, time_dt=0.02)), comm)
    assert "time.dt" in str(info.value) and str(path) in str(info.value)


@pytest.fixture
def belt_in_process(shared_tmp):
    """40 steps in process with checkpoints every 20 (the last one taken inside step 40)."""
    kw = dict(heating_Q0=5.0, heating_period=4.0, output_plots="false",
              output_field_times="[]", time_steps=40)
    case = load("conveyor_belt_small.yaml", **dict(kw, output_checkpoint_every=20))
    out = shared_tmp / "ck"
    if PETSc.COMM_WORLD.getRank() == 0:
        out.mkdir()
    PETSc.COMM_WORLD.tompi4py().Barrier()
    run_case(case, out, PETSc.COMM_WORLD, say=lambda *a: None)
    return out / "checkpoint.h5", kw


@pytest.mark.parametrize("splitting", ["strang", "lagged"])
def test_restart_in_process_from_mid_run_checkpoint(shared_tmp, splitting):
    """COMM_WORLD (1–3 ranks): 60 steps straight against a checkpoint at step 40 taken in the
    middle of a 45-step run (not at a record: θ heated since the last force evaluation),
    resumed to 60 — the same rank count: bit-identical.  With the lagged splitting the stored
    accelerations are the lagged ones: a force evaluation on restart would show."""
    comm = PETSc.COMM_WORLD
    mpi = comm.tompi4py()
    kw = dict(heating_Q0=5.0, heating_period=4.0, output_plots="false",
              output_field_times="[]", output_every=7, heating_splitting=splitting)
    dirs = {}
    for name in ("straight", "ck", "mid"):
        dirs[name] = shared_tmp / name
        if mpi.rank == 0:
            dirs[name].mkdir()
    mpi.Barrier()
    quiet = dict(say=lambda *a: None)
    run_case(load("conveyor_belt_small.yaml", **dict(kw, time_steps=60)), dirs["straight"],
             comm, **quiet)
    # 45 steps with a checkpoint at 40, then resumed from step 40 to 60 elsewhere
    run_case(load("conveyor_belt_small.yaml", **dict(kw, time_steps=45,
                                                     output_checkpoint_every=40)),
             dirs["ck"], comm, **quiet)
    case = load("conveyor_belt_small.yaml", **dict(kw, time_steps=60))
    ck = open_checkpoint(dirs["ck"] / "checkpoint.h5", case, comm)
    assert ck.step == 40 and not ck.replay and ck.ranks == mpi.size
    summary = run_case(case, dirs["mid"], comm, restart=ck, **quiet)
    assert summary["steps"] == 60 and summary["restart"]["step"] == 40
    mpi.Barrier()
    a = read_particles(dirs["straight"] / "particles_final.h5")
    b = read_particles(dirs["mid"] / "particles_final.h5")
    for k in KEYS:
        assert np.array_equal(a[k], b[k]), k
    da = read_diagnostics(dirs["straight"] / "diagnostics.h5")
    db = read_diagnostics(dirs["mid"] / "diagnostics.h5")
    assert np.array_equal(da["step"], db["step"]) and np.array_equal(da["total"], db["total"])
    mpi.Barrier()


def test_checkpoint_file_holds_the_state(belt_in_process):
    path, _ = belt_in_process
    mpi = PETSc.COMM_WORLD.tompi4py()
    if mpi.rank == 0:
        with h5py.File(path, "r") as fh:
            assert fh.attrs["format"] == "hpm_petsc checkpoint"
            assert int(fh.attrs["step"]) == 40 and bool(fh.attrs["replay"])
            assert int(fh.attrs["ranks"]) == mpi.size
            counts = fh["local_counts"][()]
            assert counts.shape == (mpi.size,)
            for k in ("X", "V", "A", "mass", "theta", "gid"):
                assert fh[f"particles/{k}"].shape[0] == counts.sum()
            for k in ("mu_raw", "mu", "pi", "pi_smooth", "pi_star", "correction"):
                assert f"grid/{k}" in fh, k
            assert json.loads(fh["case"][()])["problem"] == "conveyor_belt"
            assert not pathlib.Path(str(path) + ".tmp").exists()
    mpi.Barrier()
