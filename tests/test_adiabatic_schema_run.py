"""Case schema validation and the run() entry point (also under mpiexec -n 2)."""
import csv
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pydantic
import pytest

from hpm_petsc.adiabatic import sweeps
from hpm_petsc.adiabatic.run import run
from hpm_petsc.adiabatic.schema import (CASES, SlowFastCase, TwoOscillatorsCase,
                                        VaryingOscillatorCase, parse_case)

REPO = pathlib.Path(__file__).resolve().parents[1]


def _leaves(model, prefix=""):
    out = []
    for name, value in model:
        path = f"{prefix}_{name}" if prefix else name
        if isinstance(value, pydantic.BaseModel):
            out += _leaves(value, path)
        else:
            out.append(path)
    return out


@pytest.mark.parametrize("name", sorted(CASES))
def test_problem_key_alone_is_a_valid_case(name):
    c = parse_case({"problem": name})
    assert c.problem == name
    leaves = _leaves(c)
    assert len(leaves) == len(set(leaves))        # "_"-joined override names are unique
    assert all(k == k.lower() for k in leaves)


@pytest.mark.parametrize("name", sorted(CASES))
def test_case_files_parse_and_match_defaults(name):
    yaml = pytest.importorskip("yaml")
    data = yaml.safe_load((REPO / "cases" / f"{name}.yaml").read_text())
    c = parse_case(data)
    d = CASES[name]()
    assert c.physics == d.physics and c.time == d.time and c.integrator == d.integrator


BAD = [
    ("two_oscillators", {"physics": {"eps_min": 0.0}}),
    ("two_oscillators", {"physics": {"eps_list": [0.05, -0.01]}}),
    ("two_oscillators", {"time": {"t0": 1.0, "t1": 1.0}}),
    ("varying_oscillator", {"time": {"t0": 2.0, "t1": 0.0}}),
    ("slow_fast", {"integrator": {"name": "euler"}}),
    ("two_oscillators", {"time": {"dt": 0.0}}),
    ("varying_oscillator", {"time": {"dt": -1e-3}}),
    ("two_oscillators", {"time": {"t1": float("nan")}}),
    ("slow_fast", {"physics": {"j0": float("inf")}}),
    ("two_oscillators", {"physics": {"eps_min": 0.1, "eps_max": 0.04}}),
    ("two_oscillators", {"physcs": {}}),
    ("varying_oscillator", {"physics": {"omega": "linear", "omega_a": -2.0}}),   # omega(1) < 0
    ("slow_fast", {"physics": {"k": "quadratic", "k_a": -1.0}}),
]


@pytest.mark.parametrize("name,patch", BAD)
def test_bad_input_rejected(name, patch):
    with pytest.raises(pydantic.ValidationError):
        CASES[name].model_validate({"problem": name, **patch})


def test_wrong_problem_literal_rejected():
    with pytest.raises(pydantic.ValidationError):
        TwoOscillatorsCase.model_validate({"problem": "slow_fast"})


def _comm():
    from mpi4py import MPI
    return MPI.COMM_WORLD


def test_run_two_oscillators_any_ranks(tmp_path):
    """run() with COMM_WORLD: files on rank 0, identical summary on every rank, numbers
    identical to the serial pure-function sweep."""
    comm = _comm()
    outdir = pathlib.Path(comm.bcast(str(tmp_path), root=0)) / "to"
    case = TwoOscillatorsCase.model_validate(
        {"problem": "two_oscillators", "physics": {"eps_count": 7}, "output": {"plot": True}})
    summary = run(case, outdir, comm)
    json.dumps(summary)
    ref = sweeps.two_oscillators_sweep(case.physics.values(), steps_per_period=case.time.steps_per_period)
    assert summary["dJ"] == [float(v) for v in ref["dJ"]]
    assert summary["err_dJ"] == [float(v) for v in ref["err_dJ"]]
    allsum = comm.allgather(json.dumps(summary, sort_keys=True))
    assert all(s == allsum[0] for s in allsum)
    assert summary["fit_c"] > 0 and summary["decades_dJ"] >= 5
    for f in ("results.h5", "sweep.csv", "two_oscillators.png"):
        assert (outdir / f).stat().st_size > 0
    import h5py
    with h5py.File(outdir / "results.h5", "r") as h:
        assert np.allclose(h["sweep/dJ"][...], ref["dJ"], rtol=0, atol=0)
    with open(outdir / "sweep.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 7 and float(rows[0]["dJ"]) == ref["dJ"][0]


@pytest.mark.parametrize("cls", [VaryingOscillatorCase, SlowFastCase])
def test_run_other_cases(tmp_path, cls):
    comm = _comm()
    outdir = pathlib.Path(comm.bcast(str(tmp_path), root=0)) / "case"
    case = cls.model_validate({"problem": cls().problem, "physics": {"eps_count": 5}})
    summary = run(case, outdir, comm)
    allsum = comm.allgather(json.dumps(summary, sort_keys=True))
    assert all(s == allsum[0] for s in allsum)
    assert (outdir / "results.h5").exists() and (outdir / "sweep.csv").exists()
    assert len(list(outdir.glob("*.png"))) == 1
    if cls is VaryingOscillatorCase:
        assert 0.8 <= summary["slope"] <= 1.2
    else:
        assert summary["slope_dist"] >= 0.8 and summary["slope_dEred"] >= 0.8


@pytest.mark.serial
def test_default_fig21_sweep_fresh_process(tmp_path):
    """The default 25-eps Fig. 2.1 case runs in a fresh interpreter (imports + JIT/cache load).
    Its run time is measured by scripts/bench_adiabatic.py, not asserted here."""
    code = ("import pathlib,sys;from hpm_petsc.adiabatic.schema import TwoOscillatorsCase;"
            "from hpm_petsc.adiabatic.run import run;"
            "s=run(TwoOscillatorsCase(),pathlib.Path(sys.argv[1]),None);"
            "assert s['eps_count']>=25")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_COMM", "PMIX", "PMI_"))}
    subprocess.run([sys.executable, "-c", code, str(tmp_path)], check=True, env=env, cwd=REPO)
    assert (tmp_path / "results.h5").exists()
