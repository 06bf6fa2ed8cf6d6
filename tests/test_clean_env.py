"""Issue 10: the README's "after set-up you can work directly" path works in a shell with
nothing exported — `source .venv/bin/activate`, `python -m hpm_petsc`, the `hpm-petsc`
entry point and pytest all import Debian's petsc4py (whose .pth needs PETSC_DIR at start-up;
the set-up writes a plain path line into the venv)."""
import os
import subprocess
import sys

import pytest
from conftest import ROOT


@pytest.mark.serial
def test_activated_venv_works_with_nothing_exported():
    venv = ROOT / ".venv" / "bin" / "activate"
    if not venv.exists() or not sys.prefix.startswith(str(ROOT / ".venv")):
        pytest.skip("not running from the project's .venv")
    res = subprocess.run([str(ROOT / "scripts" / "check_clean_env"), "tests/test_kernels.py",
                          "tests/test_smoothing.py"], capture_output=True, text=True,
                         timeout=600, env={"PATH": os.environ.get("PATH", "/usr/bin:/bin")})
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    assert " passed" in res.stdout and "failed" not in res.stdout
