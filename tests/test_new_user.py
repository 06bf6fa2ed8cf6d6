"""Issue 10, "found when tried as a new user would": grid options go through the case, a
mistyped option is an error, a solver failure is not blamed on the time step, a blow-up
prints one line (no matplotlib warnings), thermodynamic constants are checked.

The refusals run through cli.main in this process (conftest.cli_in_process: the options go
to PETSc's database as in a fresh process), so they also run under mpiexec -n 2 / -n 3, where
every rank refuses and rank 0 says it; what only a fresh process shows (matplotlib's warnings
on stderr) runs in one.  PETSc's own options that are used (by a solver, or at PetscFinalize)
pass: test_cli.test_overrides_reach_the_run_and_log_view."""

import pytest
from conftest import CASES, PETSc, cli_in_process, run_cli

COLUMN = CASES / "hydrostatic_column.yaml"


def one_line(res, code):
    """Status `code`, one line on stderr, no traceback; in process at ranks > 0 nothing on
    stderr (returns None there)."""
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == code, res.stderr
    assert "Traceback" not in res.stderr + res.stdout, res.stderr
    if PETSc.COMM_WORLD.getRank() != 0:  # (the fresh processes run in the serial pass)
        assert not lines, res.stderr
        return None
    assert len(lines) == 1, res.stderr
    return lines[0]


@pytest.mark.parametrize("opts,key", [
    (["-da_grid_x", "33"], "-da_grid_x"),
    (["-da_refine", "1"], "-da_refine"),
    (["-tiem_dt", "5"], "-tiem_dt"),
    (["-smoothing_alpha", "0.3", "-smooth_ksp_tpye", "gmres"], "-smooth_ksp_tpye"),
], ids=["da_grid_x", "da_refine", "typo", "solver typo"])
def test_unknown_and_grid_options_are_refused(shared_tmp, opts, key):
    out = shared_tmp / "out"
    line = one_line(cli_in_process(COLUMN, *opts, "-time_steps", "5", "-output_dir", out), 2)
    assert line is None or (key in line and line.startswith("hpm_petsc: error: command line"))
    PETSc.COMM_WORLD.tompi4py().Barrier()
    assert not out.exists() or not any(out.iterdir())  # nothing written


def test_solver_failure_is_not_blamed_on_the_time_step(shared_tmp):
    """A smoothing KSP that cannot converge (1 iteration allowed) is reported as a solver
    failure naming the -smooth_* options (exit 2: it fails in the set-up's first solve), not
    as 'reduce -time_dt'."""
    res = cli_in_process(CASES / "conveyor_belt_small.yaml", "-smooth_ksp_max_it", "1",
                         "-time_steps", "5", "-output_dir", shared_tmp / "o", "-output_plots",
                         "false")
    line = one_line(res, 2)
    assert line is None or ("smoothing" in line and "-smooth_" in line
                            and "time_dt" not in line)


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
