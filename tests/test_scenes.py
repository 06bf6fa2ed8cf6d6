"""The scene architecture (issue 7): scenes are found by their files, the engine names none,
and the docs/scenes.md example (warm_bubble: one file + one case file) runs and rises."""
import pathlib

import numpy as np
from conftest import PETSc, load

from hpm_petsc.io.state import read_particles
from hpm_petsc.run import run_case
from hpm_petsc.scenes import all_scenes

ENGINE = pathlib.Path(__file__).resolve().parents[1] / "hpm_petsc"


def test_engine_names_no_scene():
    """run.py, stepping/, physics/, kernels/, io/, diagnostics/ and initialisation/ contain no
    scene name: a scene is found by its file (hpm_petsc/scenes/NAME.py) alone."""
    names = set(all_scenes())
    assert {"hydrostatic_column", "conveyor_belt", "geostrophic_balance", "inertial_oscillation",
            "beta_plane", "warm_bubble"} <= names
    files = [ENGINE / "run.py"] + [p for sub in ("stepping", "physics", "kernels", "io",
                                                 "diagnostics", "initialisation")
                                   for p in (ENGINE / sub).glob("*.py")]
    for path in files:
        text = path.read_text()
        for name in names:
            assert name not in text, f"{path.name} names the scene {name}"


def test_warm_bubble_rises(shared_tmp):
    """The docs example: a pressure-neutral warm bubble (θ·(1 + ε G), m/(1 + ε G)) rises —
    the mass-weighted vertical velocity of the bubble's particles is upward after t = 2 — and
    the modified energy is conserved to ≤ 1e-2 of the bubble's energy."""
    case = load("warm_bubble.yaml", time_steps=200, output_every=20, output_field_times="[]",
                output_plots="false", output_progress="false")
    s = run_case(case, shared_tmp, PETSc.COMM_WORLD, say=lambda *a: None)
    a = read_particles(shared_tmp / "particles_initial.h5")
    b = read_particles(shared_tmp / "particles_final.h5")
    r2 = np.sum((a["X"] - np.array([np.pi, 2.0])) ** 2, axis=1)
    inside = r2 < 0.25 ** 2
    assert inside.sum() > 10
    w = b["V"][inside, -1]
    assert np.all(w > 0) and w.mean() > 5 * np.abs(b["V"][~inside, -1]).mean()
    assert s["energy_rel_error_max"] <= 1e-2
