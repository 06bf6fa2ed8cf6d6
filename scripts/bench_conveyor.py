"""Benchmark of the paper-size conveyor belt (a benchmark, not a test).

1. Time per step at 1 and 2 ranks, split by stage (from summary.json of short runs of
   cases/conveyor_belt.yaml: 128², 239 104 particles, α = 0.3927), for
     default   the case as it is: midpoint heating (one force evaluation), fft smoother
     no_heat   the same with heating off (-heating_Q0 0: no heating work at all)
     strang    -heating_splitting strang -smoothing_solver mg (the scheme before issue 9)
     lagged    -heating_splitting lagged
   interleaved: --repeat rounds over all configurations, the best ms/step of each kept.
2. A triad (a = b + s·c, numba, 2²⁴ doubles) in the same process: the single-core streaming
   bandwidth B, and the ratio ms/step ÷ (bytes per particle × particles ÷ B) with the
   memory-traffic floor of one fused step, 144 bytes per particle heated (X, V, A read and
   written: 96; m, θ read and θ written: 24; X, θ read again by the gather: 24) and 136
   without heating (no θ write).
3. Compiled (numba) deposit / gather against a plain numpy implementation of the same
   cubic-B-spline deposit (np.bincount) and gather (fancy indexing), checked to agree.
4. --full: the whole 3000-step paper run at 2 ranks, wall time.

    python scripts/bench_conveyor.py [--steps 200] [--ranks 1 2] [--repeat 3] [--full]
Prints tables and writes output/bench_conveyor.json.
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1")
sys.path.insert(0, str(ROOT))


CONFIGS = {
    "default": [],
    "no_heat": ["-heating_Q0", "0"],
    "strang": ["-heating_splitting", "strang", "-smoothing_solver", "mg"],
    "lagged": ["-heating_splitting", "lagged"],
}
BYTES = {True: 144, False: 136}  # per particle per step, heated / not (see the docstring)


def run_case(np_, steps, config, out, extra=()):
    cmd = [sys.executable, "-m", "hpm_petsc", str(ROOT / "cases" / "conveyor_belt.yaml"),
           "-time_steps", str(steps), "-output_dir", str(out), "-output_plots", "false",
           "-output_field_times", "[]", "-output_progress", "false", "-output_every",
           str(steps), *CONFIGS[config], *extra]
    if np_ > 1:
        cmd = ["mpiexec", "-n", str(np_)] + cmd
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=ENV)
    if res.returncode:
        raise SystemExit(f"bench_conveyor: run failed: {res.stderr.strip()[-500:]}")
    s = json.loads((out / "summary.json").read_text())
    return dict(ranks=np_, config=config, steps=steps, particles=s["particles"],
                ms_per_step=1e3 * s["time_per_step_s"], wall_time_s=s["wall_time_s"],
                kinetic_energy_ratio=s["kinetic_energy_final"] / max(s["kinetic_energy_max"],
                                                                     1e-300),
                splitting=s.get("heating_splitting"), solver=s.get("smoother_solver"),
                stage_ms_per_step={k: 1e3 * v / steps for k, v in
                                   s.get("loop_stage_times_s", s["stage_times_s"]).items()},
                smoother_iterations_last=s.get("smoother_iterations_last"))


def cubic_weights(t):
    omt = 1.0 - t
    return np.stack([omt ** 3 / 6, (3 * t ** 3 - 6 * t ** 2 + 4) / 6,
                     (-3 * t ** 3 + 3 * t ** 2 + 3 * t + 1) / 6, t ** 3 / 6], axis=-1)


def cubic_dweights(t):
    return np.stack([-0.5 * (1 - t) ** 2, 1.5 * t ** 2 - 2 * t, -1.5 * t ** 2 + t + 0.5,
                     0.5 * t ** 2], axis=-1)


def numpy_reference(X, q, field, nx, nz, h):
    """Periodic-x, interior-z cubic deposit and gather with numpy only."""
    sx, sz = X[:, 0] / h, X[:, 1] / h
    jx, jz = np.floor(sx).astype(int), np.floor(sz).astype(int)
    tx, tz = sx - jx, sz - jz
    wx, wz = cubic_weights(tx), cubic_weights(tz)
    dwx, dwz = cubic_dweights(tx), cubic_dweights(tz)
    ix = (jx[:, None] - 1 + np.arange(4)) % nx
    iz = jz[:, None] - 1 + np.arange(4)
    idx = (iz[:, :, None] * nx + ix[:, None, :]).reshape(len(q), 16)
    w = (wz[:, :, None] * wx[:, None, :]).reshape(len(q), 16)
    dep = np.bincount(idx.ravel(), (q[:, None] * w).ravel(), minlength=nx * nz)
    f = field[idx]
    gx = np.sum(f * (wz[:, :, None] * dwx[:, None, :]).reshape(-1, 16), axis=1) / h
    gz = np.sum(f * (dwz[:, :, None] * wx[:, None, :]).reshape(-1, 16), axis=1) / h
    return dep, np.stack([gx, gz], axis=1)


def kernel_speedup(reps=10):
    from hpm_petsc.kernels import cubic2d
    L, nx, nz = 2 * np.pi, 128, 129
    h = L / 128
    xs = (np.arange(512) + 0.5) * (L / 512)
    zs = 0.5 + np.arange(1, 472) * (h / 4)
    m = np.meshgrid(xs, zs, indexing="ij")
    X = np.stack([m[0].ravel(), m[1].ravel()], axis=1)
    X = X[X[:, 1] < L - 2 * h]  # interior in z: the numpy reference does not fold walls
    rng = np.random.default_rng(0)
    q = rng.uniform(1, 2, len(X))
    field = rng.normal(size=nx * nz)
    lo, inv_h = np.zeros(2), np.full(2, 1 / h)
    nn, per = np.array([128, 129]), np.array([1, 0])
    gs, gm = np.array([-2, 0, 0]), np.array([132, 129, 1])
    local = np.zeros(132 * 129)
    fl = np.zeros(132 * 129)
    f2 = field.reshape(nz, nx)
    fl.reshape(129, 132)[:, 2:130] = f2
    fl.reshape(129, 132)[:, :2] = f2[:, -2:]
    fl.reshape(129, 132)[:, 130:] = f2[:, :2]
    A = np.zeros_like(X)
    th = np.ones(len(X))
    cubic2d.deposit(X, q, lo, inv_h, 3, nn, per, gs, gm, local)
    cubic2d.accelerations(X, fl, th, 0.0, lo, inv_h, 3, nn, per, gs, gm, A)
    dep_ref, grad_ref = numpy_reference(X, q, field, nx, nz, h)
    lg = local.reshape(129, 132)
    owned = lg[:, 2:130].copy()
    owned[:, :2] += lg[:, 130:]
    owned[:, -2:] += lg[:, :2]
    assert np.allclose(owned.ravel(), dep_ref, rtol=1e-12, atol=1e-12)
    assert np.allclose(-A, grad_ref, rtol=1e-10, atol=1e-10)

    def best(fn):
        ts = []
        for _ in range(reps):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
        return 1e3 * min(ts)

    t_dep = best(lambda: cubic2d.deposit(X, q, lo, inv_h, 3, nn, per, gs, gm, local))
    t_gat = best(lambda: cubic2d.accelerations(X, fl, th, 0.0, lo, inv_h, 3, nn, per, gs, gm, A))
    t_np = best(lambda: numpy_reference(X, q, field, nx, nz, h))
    return dict(particles=len(X), numba_deposit_ms=t_dep, numba_gather_ms=t_gat,
                numpy_deposit_plus_gather_ms=t_np, speedup=t_np / (t_dep + t_gat))


def triad_bandwidth(n=1 << 24, reps=7):
    """Single-core streaming bandwidth (bytes/s) of a = b + s·c (3 × 8 bytes per element)."""
    import numba

    @numba.njit(cache=False)
    def triad(a, b, c, s):
        for i in range(a.shape[0]):
            a[i] = b[i] + s * c[i]

    a, b, c = np.zeros(n), np.ones(n), np.full(n, 2.0)
    triad(a, b, c, 0.5)
    best = min(_timed(lambda: triad(a, b, c, 0.5)) for _ in range(reps))
    return 24.0 * n / best


def _timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--configs", nargs="+", default=list(CONFIGS))
    ap.add_argument("--full", action="store_true", help="also the 3000-step run at 2 ranks")
    args = ap.parse_args()
    out = ROOT / "output" / "bench_conveyor"
    out.mkdir(parents=True, exist_ok=True)
    bw = triad_bandwidth()
    result = dict(kernels=kernel_speedup(), triad_GB_s=bw / 1e9, runs=[])
    k = result["kernels"]
    print(f"kernels ({k['particles']} particles, 128²): numba deposit {k['numba_deposit_ms']:.2f} ms,"
          f" gather {k['numba_gather_ms']:.2f} ms; numpy (bincount) deposit+gather "
          f"{k['numpy_deposit_plus_gather_ms']:.1f} ms; speed-up {k['speedup']:.1f}×")
    print(f"triad: {bw / 1e9:.1f} GB/s (one core)")
    best = {}
    for rnd in range(args.repeat):  # interleaved rounds: machine noise hits all alike
        for config in args.configs:
            for n in args.ranks:
                r = run_case(n, args.steps, config, out / f"{config}_np{n}")
                key = (config, n)
                if key not in best or r["ms_per_step"] < best[key]["ms_per_step"]:
                    best[key] = r
    print(f"{'config':8s} {'ranks':>5s} {'ms/step':>8s} {'floor ms':>8s} {'ratio':>6s}  stages (ms/step)")
    for (config, n), r in sorted(best.items(), key=lambda kv: (list(CONFIGS).index(kv[0][0]),
                                                               kv[0][1])):
        heated = config != "no_heat"
        floor_ms = 1e3 * BYTES[heated] * r["particles"] / (n * bw)  # n cores stream n× B
        r["floor_ms_per_step"] = floor_ms
        r["ratio_to_floor"] = r["ms_per_step"] / floor_ms
        result["runs"].append(r)
        stages = ", ".join(f"{a} {b:.2f}" for a, b in r["stage_ms_per_step"].items())
        print(f"{config:8s} {n:5d} {r['ms_per_step']:8.2f} {floor_ms:8.2f} "
              f"{r['ratio_to_floor']:6.2f}  [{stages}]")
    if args.full:
        r = run_case(2, 3000, "default", out / "full_np2",
                     extra=["-output_every", "10"])
        result["full_run_np2"] = r
        print(f"full paper run (3000 steps, 2 ranks): {r['wall_time_s']:.1f} s wall, "
              f"{r['ms_per_step']:.2f} ms/step, E_kin(30)/max E_kin = "
              f"{r['kinetic_energy_ratio']:.4e}")
    path = ROOT / "output" / "bench_conveyor.json"
    path.write_text(json.dumps(result, indent=2))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
