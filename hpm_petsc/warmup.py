"""Fill numba's on-disk cache for the kernels the cases use: `python -m hpm_petsc.warmup`.

The compiled kernels (`cache=True`) are kept next to their sources (__pycache__); a fresh
clone has none, and the first run of each kernel compiles it (≈ 1–3 s each, ≈ 30 s for all).
The set-up (scripts/_env.sh, when it builds the environment) runs this once: a few steps of
each HPM scene and integrator choice and of the §2 model problems, output in a temporary
directory.  It
changes no result, only when the compilation happens.
"""
import sys
import tempfile

QUIET = ["-output_plots", "false", "-output_progress", "false", "-output_field_times", "[]",
         "-time_steps", "2", "-output_every", "1"]
RUNS = [
    ("hydrostatic_column_perturbed.yaml", []),
    ("conveyor_belt_small.yaml", []),
    ("conveyor_belt_small.yaml", ["-heating_splitting", "strang"]),
    ("conveyor_belt_small.yaml", ["-smoothing_solver", "fft"]),
    ("conveyor_belt_small.yaml", ["-integrator_name", "rk4"]),
    ("geostrophic_balance_small.yaml", []),
    ("inertial_oscillation_small.yaml", []),
    ("beta_plane_small.yaml", []),
    ("rotating_conveyor_belt_small.yaml", []),
]
# the §2 model problems (their own schema: no time_steps; one ε, no plots)
ADIABATIC = ["-physics_eps_list", "[0.1]", "-output_plot", "false"]
RUNS += [("two_oscillators.yaml", ADIABATIC + ["-integrator_name", name])
         for name in ("verlet", "yoshida4", "yoshida6", "rk4", "gbs")]
RUNS += [("slow_fast.yaml", ADIABATIC), ("varying_oscillator.yaml", ADIABATIC)]


def main():
    import pathlib
    import subprocess
    cases = pathlib.Path(__file__).resolve().parents[1] / "cases"
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for k, (case, extra) in enumerate(RUNS):
            quiet = QUIET if extra[:1] != ADIABATIC[:1] else []
            cmd = [sys.executable, "-m", "hpm_petsc", str(cases / case), *quiet, *extra,
                   "-output_dir", f"{tmp}/{k}"]
            res = subprocess.run(cmd, capture_output=True, text=True)
            if res.returncode:
                failed += 1
                print(f"hpm_petsc.warmup: {case} {' '.join(extra)}: exit {res.returncode}: "
                      f"{res.stderr.strip()[-300:]}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
