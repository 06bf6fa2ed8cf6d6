"""Benchmark of the particle–mesh kernel sets (a benchmark, not a test).

deposit + accelerations (gather fused with θ) per call, best of --reps after a warm-up, for
  1D: the column, 2048 cells on [0, 2π], walls, 8192 particles (4 per cell)
  2D: the paper's slice, 128×128 cells on [0, 2π]², periodic x, walls z, 239 104 particles
  3D: 32×32×32 cells on [0, 2π]³, periodic x and y, walls z, 262 144 particles
particles uniformly random (unsorted) with z ∈ (0.5, 2π − Δz), each with the fast set
(`kernel_set(d, 3)`: cubic1d / cubic2d / cubic3d) and the generic one.  Serial ghosted local
arrays as a one-rank DMDA gives them (stencil width 2).  Run single-threaded:

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python scripts/bench_kernels.py [--reps 7]
Prints a table and writes output/bench_kernels.json.
"""
import argparse
import json
import pathlib
import platform
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hpm_petsc.kernels import GENERIC, kernel_set  # noqa: E402

WIDTH = 2
CASES = {
    "1d": dict(cells=(2048,), periodic=(0,), particles=8192),
    "2d": dict(cells=(128, 128), periodic=(1, 0), particles=239_104),
    "3d": dict(cells=(32, 32, 32), periodic=(1, 1, 0), particles=262_144),
}


def setup(cells, periodic, particles, seed=0):
    d = len(cells)
    L = 2 * np.pi
    cells = np.array(cells, dtype=np.int64)
    periodic = np.array(periodic, dtype=np.int64)
    nnodes = np.where(periodic, cells, cells + 1).astype(np.int64)
    lo = np.zeros(d)
    h = np.full(d, L) / cells
    inv_h = 1.0 / h
    gs = np.zeros(3, dtype=np.int64)
    gm = np.ones(3, dtype=np.int64)
    for a in range(d):
        gs[a] = -WIDTH if periodic[a] else 0
        gm[a] = nnodes[a] + (2 * WIDTH if periodic[a] else 0)
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.0, L, size=(particles, d))
    X[:, -1] = rng.uniform(0.5, L - h[-1], particles)
    q = rng.uniform(0.5, 2.0, particles)
    theta = rng.uniform(0.9, 1.1, particles)
    field = rng.normal(size=int(np.prod(gm)))
    args = (lo, inv_h, 3, nnodes, periodic, gs, gm)
    return X, q, theta, field, args


def best(fn, reps):
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e3 * min(ts)


def bench(name, spec, reps):
    X, q, theta, field, args = setup(**spec)
    d = X.shape[1]
    out = np.zeros(field.size)
    A = np.zeros_like(X)
    res = {}
    ref = {}
    for label, ks in (("fast", kernel_set(d, 3)), ("generic", GENERIC)):
        out[:] = 0.0
        assert ks.deposit(X, q, *args, out) == -1  # warm-up (compiles or loads the cache)
        assert ks.accelerations(X, field, theta, 9.81, *args, A) == -1
        ref[label] = (out.copy(), A.copy())
        t_dep = best(lambda: ks.deposit(X, q, *args, out), reps)
        t_acc = best(lambda: ks.accelerations(X, field, theta, 9.81, *args, A), reps)
        res[label] = dict(deposit_ms=t_dep, accelerations_ms=t_acc, total_ms=t_dep + t_acc)
    for i in range(2):  # the two sets compute the same thing
        a, b = ref["fast"][i], ref["generic"][i]
        assert np.abs(a - b).max() <= 1e-13 * np.abs(b).max()
    res["speedup"] = res["generic"]["total_ms"] / res["fast"]["total_ms"]
    res.update(particles=int(X.shape[0]), cells=list(spec["cells"]),
               periodic=list(spec["periodic"]), nodes=int(field.size))
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=7)
    args = ap.parse_args()
    result = dict(reps=args.reps, machine=platform.processor() or platform.machine(),
                  cases={name: bench(name, spec, args.reps) for name, spec in CASES.items()})
    c = result["cases"]
    for label in ("fast", "generic"):
        result[f"ratio_3d_2d_{label}"] = c["3d"][label]["total_ms"] / c["2d"][label]["total_ms"]
    print(f"{'case':<5}{'set':<9}{'particles':>10}{'deposit ms':>12}{'accel ms':>10}"
          f"{'total ms':>10}{'ns/particle':>13}")
    for name, r in c.items():
        for label in ("fast", "generic"):
            t = r[label]
            print(f"{name:<5}{label:<9}{r['particles']:>10}{t['deposit_ms']:>12.2f}"
                  f"{t['accelerations_ms']:>10.2f}{t['total_ms']:>10.2f}"
                  f"{1e6 * t['total_ms'] / r['particles']:>13.1f}")
    print(f"speedup fast/generic: 1d {c['1d']['speedup']:.2f}x, 2d {c['2d']['speedup']:.2f}x, "
          f"3d {c['3d']['speedup']:.2f}x")
    print(f"3d/2d total: fast {result['ratio_3d_2d_fast']:.2f} (target <= 4), "
          f"generic {result['ratio_3d_2d_generic']:.2f}")
    out = ROOT / "output" / "bench_kernels.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
