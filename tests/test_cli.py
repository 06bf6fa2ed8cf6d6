"""Command line: bad input → status 2 with one line and no traceback (≥ 15 malformed case
files and bad option values), a blow-up → status 3 with the step and output kept, overrides,
-help, the adiabatic cases through the same CLI."""
import json

import pytest
from conftest import CASES, ROOT, run_cli

from hpm_petsc.scenes.hydrostatic_column import HydrostaticColumnCase as ColumnCase
from hpm_petsc.config.loader import leaves, option_name

BAD = sorted((ROOT / "tests" / "bad_cases").glob("*.yaml"))

BAD_OPTIONS = [
    ["-time_dt", "abc"], ["-time_stepz", "10"], ["-grid_cells", "[60]", "-smoothing_levels", "4"],
    ["-time_dt"], ["-output_dir", "/proc/none/x"], ["-grid_order", "7"], ["-time_steps", "-5"],
    ["-probes", "[{z:1}"], ["-column_z_end", "9"], ["-physics_g", "0"],
    ["-grid_periodic", "[true]"], ["-time_dt", "nan"], ["-smooth_ksp_type", "bogus",
                                                         "-smoothing_alpha", "0.3"],
]


def one_line_error(res, *needles):
    assert res.returncode == 2, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.stderr and "Traceback" not in res.stdout
    assert lines[0].startswith("hpm_petsc: error: ")
    for n in needles:
        assert n in lines[0]
    return lines[0]


@pytest.mark.serial
def test_enough_malformed_cases():
    assert len(BAD) >= 15 and len(BAD_OPTIONS) >= 10


@pytest.mark.serial
@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_malformed_case_file(path, tmp_path):
    res = run_cli(path, "-output_dir", tmp_path / "out")
    one_line_error(res, path.name)
    out = tmp_path / "out"
    # nothing written for bad input (errors found while setting up leave at most the empty dir)
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.serial
@pytest.mark.parametrize("opts", BAD_OPTIONS, ids=[" ".join(o) for o in BAD_OPTIONS])
def test_bad_option_value(opts, tmp_path):
    out = tmp_path / "out"
    if "-output_dir" not in opts:
        opts = opts + ["-output_dir", str(out)]
    res = run_cli(CASES / "hydrostatic_column.yaml", *opts)
    # PETSc itself rejects a bad PETSc option value: the line names "PETSc options"
    one_line_error(res, "PETSc" if opts[0].startswith("-smooth_") else opts[0])


@pytest.mark.serial
def test_bad_input_keeps_earlier_output(tmp_path):
    out = tmp_path / "out"
    ok = run_cli(CASES / "hydrostatic_column.yaml", "-time_steps", "20", "-output_dir", out)
    assert ok.returncode == 0, ok.stderr
    before = (out / "summary.json").read_bytes()
    bad = run_cli(CASES / "hydrostatic_column.yaml", "-time_dt", "-1", "-output_dir", out)
    one_line_error(bad, "-time_dt")
    assert (out / "summary.json").read_bytes() == before


@pytest.mark.serial
def test_missing_file_and_no_args(tmp_path):
    one_line_error(run_cli(tmp_path / "nope.yaml"), "nope.yaml", "no such case file")
    res = run_cli()
    assert res.returncode == 2 and "usage" in res.stderr


@pytest.mark.serial
def test_blow_up_is_reported_with_step_and_output_kept(tmp_path):
    """Δt = 0.03 violates the acoustic CFL: status 3, a message with the step and cause,
    the diagnostics recorded so far intact, summary.json marked blow-up."""
    from hpm_petsc.io.diagnostics import read_diagnostics
    out = tmp_path / "out"
    res = run_cli(CASES / "hydrostatic_column_perturbed.yaml", "-time_dt", "0.03",
                  "-output_dir", out)
    assert res.returncode == 3
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "blow-up at step" in lines[0] and "time step" in lines[0]
    assert "Traceback" not in res.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "blow-up" and 0 < s["steps"] < 10000
    d = read_diagnostics(out / "diagnostics.h5")
    assert len(d["time"]) >= 1 and d["attrs"]["status"] == "blow-up"


@pytest.mark.serial
def test_overrides_reach_the_run_and_help_lists_options(tmp_path):
    out = tmp_path / "o"
    res = run_cli(CASES / "hydrostatic_column.yaml", "-time_dt", "0.005", "-time_steps", "7",
                  "-output_dir", out, "-log_view", "-probes", "[{z: 1.5, dz: 1.0e-4}]")
    assert res.returncode == 0, res.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["dt"] == 0.005 and s["steps"] == 7
    assert s["probes"][0]["z0"] == 1.5  # a YAML list with spaces survives the command line
    for key in ("case", "ranks", "steps", "particles", "wall_time_s", "time_per_step_s",
                "stage_times_s", "max_speed_final", "kinetic_energy_final", "kinetic_energy_max",
                "energy_rel_error_max", "petsc_version"):
        assert key in s
    assert {"deposit", "gather", "push", "exner"} <= set(s["stage_times_s"])
    assert "hpm_deposit" in res.stdout and "hpm_gather" in res.stdout  # -log_view events
    assert (out / "particles_final.h5").exists() and (out / "diagnostics.h5").exists()
    res = run_cli(CASES / "hydrostatic_column.yaml", "-help")
    assert res.returncode == 0
    for path, _ in leaves(ColumnCase):
        assert f"-{option_name(path)} " in res.stdout


@pytest.mark.serial
def test_exponent_floats_without_a_dot(tmp_path):
    """1e-3 (YAML 1.1 would read a string) is a float, in options and in case files."""
    res = run_cli(CASES / "hydrostatic_column.yaml", "-time_dt", "5e-3", "-time_steps", "3",
                  "-output_dir", tmp_path / "o")
    assert res.returncode == 0, res.stderr
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["dt"] == 0.005


def test_option_names_are_unique():
    names = [option_name(p) for p, _ in leaves(ColumnCase)]
    assert len(names) == len(set(names))


@pytest.mark.serial
def test_adiabatic_case_through_cli(tmp_path):
    out = tmp_path / "two"
    res = run_cli(CASES / "two_oscillators.yaml", "-physics_eps_count", "5", "-output_dir", out)
    assert res.returncode == 0, res.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["case"] == "two_oscillators" and len(s["eps"]) == 5
