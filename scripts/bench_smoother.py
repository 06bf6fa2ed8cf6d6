"""Benchmark the Helmholtz smoother per solve at 128×128 on [0,2π]² (periodic x, walls z):
mg at rtol 1e-10 and 1e-8, cholesky (one factorisation reused) and fft (FFT + Thomas, exact).

    python scripts/bench_smoother.py [--n 128] [--alpha 0.3927] [--levels 5] [--repeat 50]
                                     [--solvers mg:1e-10,mg:1e-8,cholesky,fft]
                                     [--json output/bench_smoother.json] [PETSc options]
    mpiexec -n 2 python scripts/bench_smoother.py --json output/bench_smoother_np2.json

Cold: zero initial guess.  Warm: previous solution as initial guess, RHS changed by ~1e-3
relative (what the HPM time loop sees; the exact solvers ignore the guess).  Times are medians
over --repeat solves (max over ranks); err = max |x − x_ref| / max |x_ref| against mg at rtol
1e-14.  Extra arguments are PETSc options, e.g. -smooth_mg_levels_ksp_type richardson (mg and
cholesky read them; fft reads none).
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
ap.add_argument("--repeat", type=int, default=50)
ap.add_argument("--solvers", default="mg:1e-10,mg:1e-8,cholesky,fft",
                help="comma-separated SOLVER[:RTOL] (rtol matters for mg only)")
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
x, z = grid.owned_mesh()
rng = np.random.default_rng(1 + mpi.rank)
src = grid.global_vec()
base = 1.0 + 0.3 * np.cos(2 * x) * np.cos(z) + 0.1 * np.sin(5 * x + 3 * z)
base = base + 0.01 * rng.standard_normal(np.broadcast_shapes(x.shape, z.shape))
dst = grid.global_vec()


def timed(fn):
    mpi.Barrier()
    t = time.perf_counter()
    fn()
    return mpi.allreduce(time.perf_counter() - t, op=MPI.MAX)


def max_rel(a, b):
    num = mpi.allreduce(float(np.max(np.abs(grid.owned(a) - grid.owned(b)))), op=MPI.MAX)
    return num / mpi.allreduce(float(np.max(np.abs(grid.owned(b)))), op=MPI.MAX)


# reference: mg at rtol 1e-14 on the unperturbed RHS
grid.owned(src)[...] = base
ref_sm = HelmholtzSmoother(grid, args.alpha, levels=args.levels, rtol=1e-14)
ref = grid.global_vec()
ref.set(0.0)
ref_sm.apply(src, ref)
ref_sm.destroy()


def bench(solver, rtol):
    t0 = time.perf_counter()
    sm = HelmholtzSmoother(grid, args.alpha, levels=args.levels, rtol=rtol, solver=solver)
    t_setup = mpi.allreduce(time.perf_counter() - t0, op=MPI.MAX)
    grid.owned(src)[...] = base
    cold_t, cold_it = [], []
    for _ in range(args.repeat):
        dst.set(0.0)
        cold_t.append(timed(lambda: sm.apply(src, dst)))
        cold_it.append(sm.last_iterations)
    err = max_rel(dst, ref)
    warm_t, warm_it = [], []
    for k in range(args.repeat):
        grid.owned(src)[...] = base * (1.0 + 1e-3 * np.sin(0.37 * (k + 1) + x + 0 * z))
        warm_t.append(timed(lambda: sm.apply(src, dst)))
        warm_it.append(sm.last_iterations)
    pc = sm.ksp.getPC()
    res = {
        "solver": sm.solver, "rtol": rtol if sm.solver == "mg" else None,
        "levels": sm.levels, "ksp_type": sm.ksp.getType(), "pc_type": pc.getType(),
        "setup_s": t_setup, "err_vs_mg_1e-14": err,
        "cold_ms_median": 1e3 * float(np.median(cold_t)),
        "cold_ms_min": 1e3 * float(np.min(cold_t)), "cold_iterations": int(np.median(cold_it)),
        "warm_ms_median": 1e3 * float(np.median(warm_t)),
        "warm_ms_min": 1e3 * float(np.min(warm_t)), "warm_iterations": int(np.median(warm_it)),
    }
    sm.destroy()
    return res


runs = []
for item in args.solvers.split(","):
    solver, _, rtol = item.strip().partition(":")
    runs.append(bench(solver, float(rtol) if rtol else 1e-10))

res = {"ranks": comm.getSize(), "n": n, "alpha": args.alpha, "levels": args.levels,
       "repeat": args.repeat, "petsc_options": petsc_args, "runs": runs}
if mpi.rank == 0:
    print(f"Helmholtz smoother {n}x{n} periodic x, walls z, alpha={args.alpha}, "
          f"levels={args.levels}, ranks={res['ranks']} {' '.join(petsc_args)}")
    print(f"  {'solver':9s} {'rtol':>6s} {'KSP+PC':>15s} {'setup ms':>9s} {'err':>8s} "
          f"{'cold it':>7s} {'cold ms':>8s} {'warm it':>7s} {'warm ms':>8s} {'min ms':>7s}")
    for r in runs:
        rt = f"{r['rtol']:.0e}" if r["rtol"] is not None else "-"
        print(f"  {r['solver']:9s} {rt:>6s} {r['ksp_type'] + '+' + r['pc_type']:>15s} "
              f"{1e3 * r['setup_s']:9.1f} {r['err_vs_mg_1e-14']:8.1e} "
              f"{r['cold_iterations']:7d} {r['cold_ms_median']:8.3f} "
              f"{r['warm_iterations']:7d} {r['warm_ms_median']:8.3f} {r['warm_ms_min']:7.3f}")
    if args.json:
        path = pathlib.Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(res, indent=2) + "\n")
        print(f"  wrote {path}")
for v in (src, dst, ref):
    v.destroy()
grid.destroy()
