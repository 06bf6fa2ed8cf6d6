"""Benchmark the Helmholtz smoother: one solve at 128×128 on [0,2π]² (periodic x, walls z).

    python scripts/bench_smoother.py [--n 128] [--alpha 0.3927] [--levels 5] [--repeat 50]
                                     [--json output/bench_smoother.json] [PETSc options]
    mpiexec -n 2 python scripts/bench_smoother.py --json output/bench_smoother_np2.json

Cold: zero initial guess.  Warm: previous solution as initial guess, RHS changed by ~1e-3
relative (what the HPM time loop sees).  Times are medians over --repeat solves (max over ranks).
Extra arguments are PETSc options, e.g. -smooth_mg_levels_ksp_type richardson.
"""
import argparse
import json
import pathlib
import sys
import time

ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=128)
ap.add_argument("--alpha", type=float, default=0.3927)
ap.add_argument("--levels", type=int, default=5)
ap.add_argument("--rtol", type=float, default=1e-10)
ap.add_argument("--repeat", type=int, default=50)
ap.add_argument("--json", default="output/bench_smoother.json")
args, petsc_args = ap.parse_known_args()

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from hpm_petsc.petsc_env import init_petsc  # noqa: E402

PETSc = init_petsc([sys.argv[0]] + petsc_args)
import numpy as np  # noqa: E402
from mpi4py import MPI  # noqa: E402

from hpm_petsc.grid import Grid  # noqa: E402
from hpm_petsc.smoothing import HelmholtzSmoother  # noqa: E402

comm = PETSc.COMM_WORLD
mpi = comm.tompi4py()
n = args.n
grid = Grid(comm, [0.0, 0.0], [2 * np.pi, 2 * np.pi], [n, n], [1, 0])
t0 = time.perf_counter()
sm = HelmholtzSmoother(grid, args.alpha, levels=args.levels, rtol=args.rtol)
t_setup = mpi.allreduce(time.perf_counter() - t0, op=MPI.MAX)

x, z = grid.owned_mesh()
rng = np.random.default_rng(1 + mpi.rank)
src = grid.global_vec()
base = 1.0 + 0.3 * np.cos(2 * x) * np.cos(z) + 0.1 * np.sin(5 * x + 3 * z)
base = base + 0.01 * rng.standard_normal(np.broadcast_shapes(x.shape, z.shape))
grid.owned(src)[...] = base
dst = grid.global_vec()


def timed(fn):
    mpi.Barrier()
    t = time.perf_counter()
    fn()
    return mpi.allreduce(time.perf_counter() - t, op=MPI.MAX)


# cold
cold_t, cold_it = [], []
for _ in range(args.repeat):
    dst.set(0.0)
    cold_t.append(timed(lambda: sm.apply(src, dst)))
    cold_it.append(sm.last_iterations)
# warm: RHS perturbed by ~1e-3 relative each step, previous solution kept
warm_t, warm_it = [], []
for k in range(args.repeat):
    grid.owned(src)[...] = base * (1.0 + 1e-3 * np.sin(0.37 * (k + 1) + x + 0 * z))
    warm_t.append(timed(lambda: sm.apply(src, dst)))
    warm_it.append(sm.last_iterations)

pc = sm.ksp.getPC()
res = {
    "ranks": comm.getSize(), "n": n, "alpha": args.alpha, "levels": args.levels,
    "rtol": args.rtol, "ksp_type": sm.ksp.getType(), "pc_type": pc.getType(),
    "petsc_options": petsc_args, "setup_s": t_setup,
    "cold_ms_median": 1e3 * float(np.median(cold_t)), "cold_ms_min": 1e3 * float(np.min(cold_t)),
    "cold_iterations": int(np.median(cold_it)),
    "warm_ms_median": 1e3 * float(np.median(warm_t)), "warm_ms_min": 1e3 * float(np.min(warm_t)),
    "warm_iterations": int(np.median(warm_it)),
}
if mpi.rank == 0:
    print(f"Helmholtz smoother {n}x{n}, alpha={args.alpha}, levels={args.levels}, "
          f"rtol={args.rtol:g}, ranks={res['ranks']}, {res['ksp_type']}+{res['pc_type']} "
          f"{' '.join(petsc_args)}")
    print(f"  setup {1e3 * t_setup:.1f} ms")
    print(f"  {'':6s} {'iters':>6s} {'median ms':>10s} {'min ms':>8s}")
    for k in ("cold", "warm"):
        print(f"  {k:6s} {res[k + '_iterations']:6d} {res[k + '_ms_median']:10.3f} "
              f"{res[k + '_ms_min']:8.3f}")
    if args.json:
        path = pathlib.Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(res, indent=2) + "\n")
        print(f"  wrote {path}")
sm.destroy()
grid.destroy()
