"""Issue 10, "found when tried as a new user would": grid options go through the case, a
mistyped option is an error, a solver failure is not blamed on the time step, a blow-up
prints one line (no matplotlib warnings), thermodynamic constants are checked."""
import json

import pytest
from conftest import CASES, run_cli

COLUMN = CASES / "hydrostatic_column.yaml"


def one_line(res, code):
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == code, res.stderr
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    return lines[0]


@pytest.mark.serial
@pytest.mark.parametrize("opts,key", [
    (["-da_grid_x", "33"], "-da_grid_x"),
    (["-da_refine", "1"], "-da_refine"),
    (["-tiem_dt", "5"], "-tiem_dt"),
    (["-smoothing_alpha", "0.3", "-smooth_ksp_tpye", "gmres"], "-smooth_ksp_tpye"),
], ids=["da_grid_x", "da_refine", "typo", "solver typo"])
def test_unknown_and_grid_options_are_refused(tmp_path, opts, key):
    out = tmp_path / "out"
    line = one_line(run_cli(COLUMN, *opts, "-time_steps", "5", "-output_dir", out), 2)
    assert key in line and line.startswith("hpm_petsc: error: command line")
    assert not out.exists() or not any(out.iterdir())  # nothing written


@pytest.mark.serial
def test_petsc_options_that_are_used_pass(tmp_path):
    """PETSc's own options (read by a solver, or at finalize) are not 'unknown'; the summary
    records the grid the case asked for."""
    res = run_cli(COLUMN, "-smoothing_alpha", "0.2", "-smooth_ksp_type", "gmres", "-log_view",
                  "-da_processors_x", "1", "-time_steps", "5", "-output_dir", tmp_path / "o",
                  "-output_plots", "false")
    assert res.returncode == 0, res.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["cells"] == [64] and s["steps"] == 5


@pytest.mark.serial
def test_solver_failure_is_not_blamed_on_the_time_step(tmp_path):
    """A smoothing KSP that cannot converge (1 iteration allowed) is reported as a solver
    failure naming the -smooth_* options (exit 2: it fails in the set-up's first solve), not
    as 'reduce -time_dt'."""
    res = run_cli(CASES / "conveyor_belt_small.yaml", "-smooth_ksp_max_it", "1",
                  "-time_steps", "5", "-output_dir", tmp_path / "o", "-output_plots", "false")
    line = one_line(res, 2)
    assert "smoothing" in line and "-smooth_" in line and "time_dt" not in line


@pytest.mark.serial
def test_blow_up_prints_one_line_with_plots_on(tmp_path):
    """α = 0 at Δt = 0.01 on the paper grid blows up (acoustic CFL) with figures enabled and a
    field time just before the blow-up: still exactly one line on stderr."""
    res = run_cli(CASES / "conveyor_belt.yaml", "-smoothing_alpha", "0", "-time_steps", "100",
                  "-output_field_times", "[0.2]", "-output_plots", "true",
                  "-output_dir", tmp_path / "o")
    line = one_line(res, 3)
    assert "blow-up at step" in line and "time_dt" in line
    assert not res.stdout.count("Warning")
