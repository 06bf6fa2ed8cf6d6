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
    # the paths the runs above miss: the 1D tridiagonal smoother, the Strang heating's π*
    # gathers in 1D and 3D, the 2.5D slice's midpoint heating exponents
    ("hydrostatic_column_perturbed.yaml", ["-smoothing_alpha", "0.1", "-smoothing_solver", "fft"]),
    ("column_probe_heating.yaml", ["-heating_splitting", "strang"]),
    ("rotating_conveyor_belt_small.yaml", ["-heating_splitting", "strang"]),
    ("geostrophic_heating_small.yaml", []),
]
# the §2 model problems (their own schema: no time_steps; one ε, no plots)
ADIABATIC = ["-physics_eps_list", "[0.1]", "-output_plot", "false"]
RUNS += [("two_oscillators.yaml", ADIABATIC + ["-integrator_name", name])
         for name in ("verlet", "yoshida4", "yoshida6", "rk4", "gbs")]
RUNS += [("slow_fast.yaml", ADIABATIC), ("varying_oscillator.yaml", ADIABATIC)]


def direct_calls():
    """Kernels no single-rank case reaches (the migration's test runs only on more than one
    rank) and the reference kernels the tests compare the fused ones against: one call each
    with the argument types the engine and the tests use (float64, C-contiguous (n, 2); int64
    index arrays).  Types decide numba's specialisation, not sizes."""
    import numpy as np
    from .kernels import particle_mesh as pm
    from .kernels import push
    i8 = lambda *v: np.array(v, dtype=np.int64)  # noqa: E731
    pm.outside_indices(np.zeros((4, 2)), np.zeros(2), np.ones(2), i8(4, 4), i8(1, 0),
                       i8(0, 0), i8(2, 4), np.zeros(4, dtype=np.int64))
    X, V, A = np.full((4, 2), 0.5), np.zeros((4, 2)), np.zeros((4, 2))
    lo, hi, per = np.zeros(2), np.ones(2), i8(1, 0)
    pm.kick(V, A, 0.1)
    pm.drift(X, V, 0.1, lo, hi, per)
    pm.kick_drift(X, V, A, 0.1, 0.1, lo, hi, per)
    push.drift(X, V, 0.1, lo, hi, per, i8(0, 1))


def main():
    import pathlib
    import subprocess
    cases = pathlib.Path(__file__).resolve().parents[1] / "cases"
    failed = 0
    try:
        direct_calls()
    except Exception as exc:  # a warm-up failure must not stop the set-up
        failed += 1
        print(f"hpm_petsc.warmup: direct kernel calls: {exc!r}", file=sys.stderr)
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
