#!/usr/bin/env python
"""Work-precision benchmark for the §2.5 two-oscillator problem (Cotter & Reich, Fig. 2.1).

For eps = 0.04, 0.07, 0.1 and every integrator (verlet, yoshida4, yoshida6, rk4, gbs) over a
range of steps per fast period (tolerances for gbs): best-of-repeats wall time of one
integration from t0 = -10 to t1 = 10 and the error in dJ = J(t1) - J(t0) against a
yoshida6 reference (1600 and 3200 steps per period).  Prints a table, writes JSON and a PNG.

Usage:  python scripts/bench_adiabatic.py [--out DIR] [--quick]
"""
import argparse
import json
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hpm_petsc.adiabatic import study  # noqa: E402
from hpm_petsc.adiabatic.plots import plot_work_precision  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "output" / "bench_adiabatic"))
    ap.add_argument("--quick", action="store_true", help="fewer step sizes")
    ap.add_argument("--eps", type=float, nargs="+", default=[0.04, 0.07, 0.1])
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    settings = None
    if args.quick:
        settings = {m: v[::2] for m, v in study.DEFAULT_SETTINGS.items()}
    tic = time.perf_counter()
    rows = study.work_precision(args.eps, settings)
    total = time.perf_counter() - tic

    hdr = f"{'eps':>5} {'method':>9} {'setting':>9} {'nsteps':>8} {'nfev':>9} {'wall[s]':>9} {'dJ':>13} {'err(dJ)':>9}"
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        s = f"{r['setting']:.0e}" if r["method"] == "gbs" else f"{int(r['setting'])}"
        print(f"{r['eps']:5.2f} {r['method']:>9} {s:>9} {r['nsteps']:8d} {r['nfev']:9d} "
              f"{r['wall']:9.2e} {r['dJ']:13.6e} {r['err']:9.2e}")
    print()
    rec = {}
    for eps in args.eps:
        ref = [r for r in rows if r["eps"] == eps][0]
        print(f"eps={eps:g}: reference dJ = {ref['ref_dJ']:.10e} (+- {ref['ref_err']:.1e})")
        rec[str(eps)] = {}
        for label, frac in (("1e-1", 1e-1), ("1e-3", 1e-3), ("1e-5", 1e-5)):
            target = frac * abs(ref["ref_dJ"])
            best = study.cheapest(rows, eps, target)
            order = sorted(best.values(), key=lambda r: r["wall"])
            txt = ", ".join(f"{r['method']} {r['wall']:.1e}s" for r in order) or "none reached"
            print(f"   relative error {label}: {txt}")
            rec[str(eps)][label] = [{"method": r["method"], "wall": r["wall"], "setting": r["setting"]}
                                    for r in order]
    print(f"\nbenchmark wall time {total:.1f} s")
    fresh = fresh_process_sweep_seconds(out)
    print(f"default Fig. 2.1 sweep (25 eps) in a fresh process: {fresh:.2f} s (target < 10 s)")
    (out / "work_precision.json").write_text(json.dumps({"rows": rows, "cheapest": rec,
                                                         "total_wall_s": total,
                                                         "fresh_process_sweep_s": fresh},
                                                        indent=1))
    plot_work_precision(rows, out / "work_precision.png")
    print(f"wrote {out / 'work_precision.json'} and {out / 'work_precision.png'}")


def fresh_process_sweep_seconds(out):
    """Wall time of `run()` on the default two-oscillator case in a new interpreter."""
    import subprocess
    import time
    code = ("import pathlib,sys;from hpm_petsc.adiabatic.schema import TwoOscillatorsCase;"
            "from hpm_petsc.adiabatic.run import run;"
            "run(TwoOscillatorsCase(),pathlib.Path(sys.argv[1]),None)")
    target = out / "fresh_sweep"
    target.mkdir(parents=True, exist_ok=True)
    tic = time.perf_counter()
    subprocess.run([sys.executable, "-c", code, str(target)], check=True)
    return time.perf_counter() - tic


if __name__ == "__main__":
    main()
