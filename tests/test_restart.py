"""Checkpoint and restart (issue 10, item 3): the small conveyor belt with heating (Q0 = 5,
T = 4: active over the whole run) and smoothing on, 200 steps straight against 100 steps with a
checkpoint at step 100 and a restart for the remaining 100.

At the same rank count the final particles are bit-identical; across rank counts (1 → n and
n → 1) they agree to 1e-10; a checkpoint of another case or a damaged file is refused with
status 2 and one line naming the file.  Everything runs in process on PETSc.COMM_WORLD (the
command line through cli.main, conftest.cli_in_process), so in scripts/test the same checks
run at 1 rank (serial pass) and at 2 and 3 ranks (mpiexec passes, which also resume across
rank counts, COMM_WORLD ↔ COMM_SELF; every rank refuses a bad checkpoint together).  A real
`mpiexec -n 2 python -m hpm_petsc ... -restart` resumed bit for bit: test_signals.  The
in-process tests also cover a checkpoint taken in the middle of a run."""
import json
import pathlib
import shutil

import h5py
import numpy as np
import pytest
from conftest import CASES, PETSc, cli_in_process, load, parallel_only

from hpm_petsc.errors import CaseError
from hpm_petsc.io.checkpoint import open_checkpoint
from hpm_petsc.io.diagnostics import read_diagnostics
from hpm_petsc.io.state import read_particles
from hpm_petsc.run import run_case

CASE = CASES / "conveyor_belt_small.yaml"
HEAT = ["-heating_Q0", "5", "-heating_period", "4", "-output_plots", "false"]
KW = dict(heating_Q0=5.0, heating_period=4.0, output_plots="false")  # HEAT as overrides
KEYS = ("X", "V", "theta", "mass", "gid")


def _ok(res):
    assert res.returncode == 0, res.stderr
    return res


def _mpi():
    return PETSc.COMM_WORLD.tompi4py()


@pytest.fixture(scope="module")
def belt(shared_module_tmp):
    """Through the command line on COMM_WORLD: the straight 200-step run and a 100-step run
    with a checkpoint at step 100."""
    root = shared_module_tmp
    _ok(cli_in_process(CASE, *HEAT, "-time_steps", 200, "-output_dir", root / "straight"))
    _ok(cli_in_process(CASE, *HEAT, "-time_steps", 100, "-output_checkpoint_every", 100,
                       "-output_dir", root / "first"))
    return root


def _copy(src, dst):
    if _mpi().rank == 0:
        shutil.copytree(src, dst)
    _mpi().Barrier()


def test_restart_is_bit_identical(belt):
    """The first half's output directory continued with -restart to step 200 (cli.main on
    COMM_WORLD): the particles, the diagnostics series and the summary's keys of the straight
    run, bitwise."""
    out = belt / "resumed"
    _copy(belt / "first", out)
    res = _ok(cli_in_process(CASE, *HEAT, "-time_steps", 200, "-output_dir", out,
                             "-restart", out / "checkpoint.h5"))
    if _mpi().rank == 0:
        assert f"resuming at step 100 from {out / 'checkpoint.h5'}" in res.stdout
    a = read_particles(belt / "straight" / "particles_final.h5")
    b = read_particles(out / "particles_final.h5")
    assert b["attrs"]["step"] == 200 and b["attrs"]["time"] == a["attrs"]["time"]
    for k in KEYS:
        assert np.array_equal(a[k], b[k]), k
    # the heating was on and moved the fluid: the comparison is not of a resting state
    assert np.abs(a["V"]).max() > 1e-3
    # the diagnostics continue the series: the same 21 records as the straight run, bitwise
    da = read_diagnostics(belt / "straight" / "diagnostics.h5")
    db = read_diagnostics(out / "diagnostics.h5")
    for k in ("time", "step", "kinetic", "total", "max_speed"):
        assert np.array_equal(da[k], db[k]), k
    sa = json.loads((belt / "straight" / "summary.json").read_text())
    sb = json.loads((out / "summary.json").read_text())
    assert sb["status"] == "ok" and sb["steps"] == 200 and sb["restart"]["step"] == 100
    assert sb["ranks"] == _mpi().size
    for k in ("energy_rel_error_max", "kinetic_energy_max", "mass_final", "migrated_particles"):
        assert sa[k] == sb[k], k
    _mpi().Barrier()


def _serial_run(out, steps, **kw):
    """The belt on rank 0 alone (COMM_SELF); the other ranks wait."""
    if _mpi().rank == 0:
        out.mkdir(exist_ok=True)
        run_case(load("conveyor_belt_small.yaml", **dict(KW, time_steps=steps, **kw)), out,
                 PETSc.COMM_SELF, say=lambda *a: None)
    _mpi().Barrier()


@parallel_only
def test_restart_at_another_rank_count(belt, shared_tmp):
    """COMM_WORLD (2, 3 ranks) ↔ one rank: the particles are read in rank-0-first chunks and
    migrated — round-off agreement (1e-10 relative) with the straight run at the writer's rank
    count, gids and masses exact."""
    n = _mpi().size
    _serial_run(shared_tmp / "straight1", 200)
    _serial_run(shared_tmp / "first1", 100, output_checkpoint_every=100)
    # written at one rank, resumed at n
    out = shared_tmp / "resumed1to_n"
    _copy(shared_tmp / "first1", out)
    case = load("conveyor_belt_small.yaml", **dict(KW, time_steps=200))
    ck = open_checkpoint(out / "checkpoint.h5", case, PETSc.COMM_WORLD)
    assert ck.ranks == 1
    run_case(case, out, PETSc.COMM_WORLD, restart=ck, say=lambda *a: None)
    _mpi().Barrier()
    # written at n ranks (the belt fixture), resumed at one
    back = shared_tmp / "resumed_nto1"
    _copy(belt / "first", back)
    if _mpi().rank == 0:
        ck = open_checkpoint(back / "checkpoint.h5", case, PETSc.COMM_SELF)
        assert ck.ranks == n
        run_case(case, back, PETSc.COMM_SELF, restart=ck, say=lambda *a: None)
    _mpi().Barrier()
    for written, straight, resumed in ((1, shared_tmp / "straight1", out),
                                       (n, belt / "straight", back)):
        a = read_particles(straight / "particles_final.h5")
        b = read_particles(resumed / "particles_final.h5")
        assert b["attrs"]["step"] == 200
        assert np.array_equal(a["gid"], b["gid"]) and np.array_equal(a["mass"], b["mass"])
        for k in ("X", "V", "theta"):
            rel = np.abs(a[k] - b[k]).max() / np.abs(a[k]).max()
            assert rel < 1e-10, (written, k, rel)
        summary = json.loads((resumed / "summary.json").read_text())
        assert summary["restart"]["ranks_written"] == written
    _mpi().Barrier()


def _refused(res, needle):
    """Status 2, one line naming the file, no traceback (rank 0's line, nothing on the other
    ranks).  Returns the line (None on ranks > 0)."""
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    if PETSc.COMM_WORLD.getRank() != 0:
        assert not lines, res.stderr
        return None
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("hpm_petsc: error: ") and needle in lines[0], lines[0]
    return lines[0]


def test_foreign_and_damaged_checkpoints_are_refused(belt_in_process, shared_tmp):
    """In process through cli.main (every rank refuses together; rank 0 says it): a checkpoint
    of another case, a truncated one, not HDF5, a missing field, no file, another parameter,
    time.steps not beyond the checkpoint — status 2, one line naming the file, nothing
    written."""
    mpi = PETSc.COMM_WORLD.tompi4py()
    good, _ = belt_in_process
    col = shared_tmp / "column"
    _ok(cli_in_process(CASES / "hydrostatic_column.yaml", "-time_steps", 20,
                       "-output_checkpoint_every", 10, "-output_plots", "false",
                       "-output_dir", col))
    truncated = shared_tmp / "truncated.h5"
    text = shared_tmp / "text.h5"
    no_field = shared_tmp / "no_field.h5"
    if mpi.rank == 0:
        truncated.write_bytes(good.read_bytes()[:good.stat().st_size // 2])
        text.write_text("not a checkpoint\n")
        shutil.copy(good, no_field)
        with h5py.File(no_field, "a") as fh:
            del fh["grid/pi_smooth"]
    mpi.Barrier()
    cases = [(col / "checkpoint.h5", "checkpoint of another case"),
             (truncated, "truncated"), (text, "not a readable HDF5 checkpoint"),
             (no_field, "missing grid/pi_smooth"), (shared_tmp / "none.h5", "no such checkpoint")]
    for path, needle in cases:
        out = shared_tmp / f"out_{path.stem}"
        res = cli_in_process(CASE, *HEAT, "-time_steps", 200, "-output_dir", out,
                             "-restart", path)
        line = _refused(res, needle)
        assert line is None or str(path) in line
        assert not out.exists() or not any(out.iterdir())  # nothing written
    # the same case with another parameter
    res = cli_in_process(CASE, *HEAT, "-heating_Q0", "4", "-time_steps", 200, "-output_dir",
                         shared_tmp / "q4", "-restart", good)
    line = _refused(res, "checkpoint of another case")
    assert line is None or "heating.Q0" in line
    # time.steps is the total: not beyond the checkpoint's step (40) → refused
    res = cli_in_process(CASE, *HEAT, "-time_steps", 40, "-output_dir", shared_tmp / "short",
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


@pytest.fixture(scope="module")
def belt_in_process(shared_module_tmp):
    """40 steps in process with checkpoints every 20 (the last one taken inside step 40);
    read only by the tests that use it."""
    kw = dict(heating_Q0=5.0, heating_period=4.0, output_plots="false",
              output_field_times="[]", time_steps=40)
    case = load("conveyor_belt_small.yaml", **dict(kw, output_checkpoint_every=20))
    out = shared_module_tmp / "ck"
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
