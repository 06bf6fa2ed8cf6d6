"""Off-screen renders (issue 10, item 2): `python -m hpm_petsc.render DIR` without a display
writes one non-blank PNG per saved time of a 2D and a 3D run; bad arguments exit 2.  The 2D
run is rendered by a fresh `python -m hpm_petsc.render` (no DISPLAY in its environment), the
3D one by the same main() in this process (DISPLAY removed for the call): one pyvista/VTK
start-up fewer."""
import contextlib
import io
import os
import subprocess
import sys
import types

import numpy as np
import pytest
from conftest import ROOT, PETSc, load
from PIL import Image

from hpm_petsc.io.fields import read_fields
from hpm_petsc.run import run_case

pytestmark = pytest.mark.serial  # spawns the renderer

RUNS = {  # name: case, steps, rendered in a fresh process
    "2d": ("conveyor_belt_small.yaml", 100, True),
    "3d": ("rotating_conveyor_belt_small.yaml", 50, False),
}


def render(*args):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    return subprocess.run([sys.executable, "-m", "hpm_petsc.render", *map(str, args)],
                          capture_output=True, text=True, timeout=600, env=env, cwd=str(ROOT))


def render_in_process(monkeypatch, *args):
    """hpm_petsc.render.main in this process, with no display (the environment is restored
    afterwards: main sets VTK_DEFAULT_OPENGL_WINDOW when there is no DISPLAY)."""
    from hpm_petsc.render import main
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "VTK_DEFAULT_OPENGL_WINDOW"):
        monkeypatch.delenv(var, raising=False)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return types.SimpleNamespace(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


def image_problems(rgb):
    """Why an RGB image (h, w, 3, uint8) does not look like a render; [] if it does."""
    grey = rgb.astype(float).mean(axis=2)
    packed = (rgb[..., 0].astype(np.uint32) << 16) | (rgb[..., 1].astype(np.uint32) << 8) \
        | rgb[..., 2]  # one integer per RGB triple: np.unique(axis=0) is ~50x slower
    colours = len(np.unique(packed))
    background = np.all(rgb == rgb[0, 0], axis=2).mean()
    scene = rgb[:, : int(0.85 * rgb.shape[1])]  # left of the colour bar (it is red and blue)
    r, b = scene[..., 0].astype(int), scene[..., 2].astype(int)
    warm, cold = (r - b > 60).mean(), (b - r > 60).mean()
    problems = []
    if colours < 200:
        problems.append(f"{colours} distinct colours")
    if grey.std() < 15:
        problems.append(f"intensity std {grey.std():.1f}")
    if background > 0.9:
        problems.append(f"{background:.0%} background")
    if warm < 0.005 or cold < 0.005:  # θ′ > 0 in red and θ′ < 0 in blue are both on show
        problems.append(f"warm {warm:.2%}, cold {cold:.2%} of the pixels")
    return problems


def test_the_pixel_check_rejects_blank_and_flat_images():
    white = np.full((300, 400, 3), 255, np.uint8)
    noise = np.random.default_rng(0).integers(100, 110, (300, 400, 3), dtype=np.uint8)
    bar_only = white.copy()
    bar_only[50:250, 350:370] = [200, 30, 30]   # a colour bar and nothing in the scene
    bar_only[150:250, 350:370] = [30, 30, 200]
    bar_only[::7, :300] = 0                     # and some text/lines
    assert image_problems(white) and image_problems(noise) and image_problems(bar_only)


@pytest.mark.parametrize("name", list(RUNS))
def test_render_writes_a_picture_per_saved_time(tmp_path, monkeypatch, name):
    case_file, steps, fresh = RUNS[name]
    case = load(case_file, time_steps=steps, output_field_times="[0.5, 1.0]",
                output_plots="false", output_progress="false")
    run_case(case, tmp_path, PETSc.COMM_WORLD, say=lambda *a: None)
    res = render(tmp_path) if fresh else render_in_process(monkeypatch, tmp_path)
    assert res.returncode == 0, res.stderr
    times = read_fields(tmp_path / "fields.h5")["time"]
    paths = [tmp_path / f"render_t{t:g}.png" for t in times]
    assert res.stdout.split() == [str(p) for p in paths]
    for p in paths:
        rgb = np.asarray(Image.open(p).convert("RGB"))
        assert rgb.shape[0] >= 600 and rgb.shape[1] >= 800
        assert image_problems(rgb) == [], p.name


def test_bad_arguments_exit_2(tmp_path):
    for args in ((), (tmp_path / "missing",), (tmp_path, tmp_path), ("-h",)):
        res = render(*args)
        assert res.returncode == 2, args
        assert len(res.stderr.strip().splitlines()) == 1 and not res.stdout
    one_d = tmp_path / "column"
    one_d.mkdir()
    case = load("hydrostatic_column.yaml", time_steps=10, output_field_times="[0.1]",
                output_plots="false", output_progress="false")
    run_case(case, one_d, PETSc.COMM_WORLD, say=lambda *a: None)
    res = render(one_d)
    assert res.returncode == 2 and "1D" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert not list(one_d.glob("render_t*.png"))
