"""Stability map of the HPM slice: the largest stable Δt against α and the grid spacing
(a benchmark, not a test; issue 9, item 5).

Set-up: cases/conveyor_belt_small.yaml at rest — heating off (-heating_Q0 0), no
perturbation — on [0, 2π]² with cells ∈ {16, 32, 64} per direction (Δx = Δz = 2π/cells) and
α ∈ {0, 0.1, 0.2, 0.4, 0.8} (base 1 in the domain's units: the paper's α = 0.3927 = 2π/16
lies between 0.2 and 0.4; α/Δx runs from 0.25 to 8).  The column keeps the top cell empty as
the cases do (column.z_end = 2π − Δz), 16 particles per cell, exact FFT smoother
(-smoothing_solver fft; the smoother is a linear filter, its solver does not change the
stability), Störmer–Verlet with the default splitting.  The resting column is balanced to
round-off (max speed ≈ 1e-12); an unstable mode grows out of that round-off.

A run of N steps (default 500) is *stable* if it exits 0 with status "ok", the energy error
|E − E0|/|E0| stays below 1e-2 and the maximum speed over the run stays below 1e-6 (10⁶ times
the round-off level: exponential growth of a mode).  Unstable: a blow-up (exit 3) or either
bound exceeded.  For each (cells, α) the largest stable Δt is bracketed around the predicted
one ([½, 2]× the prediction, widened if needed) and bisected geometrically, 8 runs in all
(final bracket ≈ 2–4 %).

Prediction.  Linearising the HPM force −θ∇[A π(A µ)] about the background (µ = ρθ/ρ0T0,
A = (1 − α²∇²)⁻¹ applied twice: to µ and, for energy consistency, to π — physics/hpm.py)
gives acoustic waves with ω² = c_s² k² Â(k)², where c_s² = θ µ π'(µ) = κ θ π (Thermo:
π = c_p µ^κ; paper set g = c_p = R = κ = 1) and Â = 1/(1 + α²k²).  max_k c_s k Â = c_s/(2α),
and Störmer–Verlet is stable for ω Δt < 2, so

    Δt < 4α / c_s,max              (continuum, double smoothing; 2α/c_s is the bound for a
                                    single smoothing: ω_max = c_s/α, drawn for comparison)

with c_s,max the largest sound speed over the column: c_s² = κ θ_k π⁰(Z_k) over the
particles of the initial state (θ from the code's balance against π*, π⁰ = 10 + 1/Z²; the
maximum sits at the column top, θ ≈ z³/2: c_s,max ≈ 32–34).  The grid bounds the wavenumber,
which matters for α ≲ Δx: the discrete prediction uses the symbols of the cubic-B-spline
deposit and gather (sinc⁴(kh/2) each) and of the 5-point Laplacian,
ω² = c_s² |k|² [sinc⁴(k_x h/2) sinc⁴(k_z h/2)]² / (1 + (4α²/h²)(sin²(k_x h/2) + sin²(k_z h/2)))²,
maximised over |k_x|, |k_z| ≤ π/h; it is finite for α = 0 as well.

    python scripts/stability_map.py [--steps 500] [--runs 8] [--cells 16 32 64]
                                    [--alphas 0 0.1 0.2 0.4 0.8]
Writes output/stability_map.json and docs/figures/stability_map.png; also checks that a Δt
above the stable one gives the one-line blow-up message (exit 3) and records it.
"""
import argparse
import json
import math
import os
import pathlib
import shutil
import subprocess
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1")
sys.path.insert(0, str(ROOT))
CASE = ROOT / "cases" / "conveyor_belt_small.yaml"
L = 2.0 * math.pi
SPEED_BOUND = 1e-6
ENERGY_BOUND = 1e-2


def case_options(cells, alpha):
    h = L / cells
    z_end = math.floor((L - h) * 1e4) / 1e4
    return ["-grid_cells", f"[{cells}, {cells}]", "-column_z_end", f"{z_end}",
            "-smoothing_alpha", f"{alpha}", "-smoothing_solver", "fft", "-heating_Q0", "0"]


def run(cells, alpha, dt, steps, out):
    if out.exists():
        shutil.rmtree(out)
    cmd = [sys.executable, "-m", "hpm_petsc", str(CASE), "-output_dir", str(out),
           "-output_plots", "false", "-output_field_times", "[]", "-output_progress", "false",
           "-time_dt", f"{dt:.6g}", "-time_steps", str(steps),
           "-output_every", str(max(steps // 50, 1))] + case_options(cells, alpha)
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=ENV)
    elapsed = time.perf_counter() - t0
    summ = out / "summary.json"
    s = json.loads(summ.read_text()) if summ.exists() else {}
    rec = dict(dt=float(f"{dt:.6g}"), rc=res.returncode, status=s.get("status", "failed"),
               elapsed_s=elapsed, energy_rel_error_max=s.get("energy_rel_error_max"))
    if (out / "diagnostics.h5").exists():
        from hpm_petsc.io.diagnostics import read_diagnostics
        d = read_diagnostics(out / "diagnostics.h5")
        rec["max_speed_max"] = float(np.max(d["max_speed"])) if len(d["max_speed"]) else None
        rec["t_reached"] = float(d["time"][-1]) if len(d["time"]) else 0.0
    if res.returncode not in (0, 3):
        raise SystemExit(f"stability_map: unexpected failure (exit {res.returncode}): "
                         f"{res.stderr.strip()[-800:]}")
    msg = [l for l in res.stderr.strip().splitlines() if l.strip()]
    if res.returncode == 3:
        rec["message"] = msg[-1] if msg else ""
    ok = (res.returncode == 0 and rec["status"] == "ok"
          and (rec["energy_rel_error_max"] or 0.0) < ENERGY_BOUND
          and (rec.get("max_speed_max") or 0.0) < SPEED_BOUND)
    rec["stable"] = bool(ok)
    rec["reason"] = ("ok" if ok else "blow-up (exit 3)" if res.returncode == 3 else
                     "energy error" if (rec["energy_rel_error_max"] or 0.0) >= ENERGY_BOUND
                     else "speed growth")
    return rec, res


def sound_speed_max(out, kappa=1.0, pi_offset=10.0, z_min=0.25):
    """c_s,max = max_k sqrt(κ θ_k π⁰(Z_k)) from the initial particles of a run."""
    from hpm_petsc.io.state import read_particles
    p = read_particles(out / "particles_initial.h5")
    z = np.maximum(p["X"][:, -1], z_min)
    cs2 = kappa * p["theta"] * (pi_offset + 1.0 / z ** 2)
    k = int(np.argmax(cs2))
    return float(np.sqrt(cs2[k])), float(p["X"][k, -1])


def omega_max_discrete(cs, alpha, h, n=801):
    """max ω over the grid's wavenumbers for the double-smoothed, B-spline HPM force."""
    k = np.linspace(1e-6, math.pi / h, n)
    kx, kz = np.meshgrid(k, k, indexing="ij")
    sinc = lambda t: np.sinc(t / math.pi)  # sin(t)/t
    b = (sinc(kx * h / 2) * sinc(kz * h / 2)) ** 4
    lap = (4.0 / h ** 2) * (np.sin(kx * h / 2) ** 2 + np.sin(kz * h / 2) ** 2)
    w = cs * np.sqrt(kx ** 2 + kz ** 2) * b / (1.0 + alpha ** 2 * lap)
    return float(w.max())


def bisect(cells, alpha, guess, steps, runs, outroot):
    history = []

    def test(dt):
        rec, _ = run(cells, alpha, dt, steps, outroot / f"c{cells}_a{alpha}")
        history.append(rec)
        print(f"  cells {cells:3d} α {alpha:<5g} Δt {dt:.5g}: "
              f"{'stable' if rec['stable'] else 'UNSTABLE (' + rec['reason'] + ')'}", flush=True)
        return rec["stable"]

    lo, hi = 0.5 * guess, 2.0 * guess
    while not test(lo):
        hi, lo = lo, lo / 2.0
    while test(hi):
        lo, hi = hi, hi * 2.0
    while len(history) < runs:
        mid = math.sqrt(lo * hi)
        if test(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi, history


def blowup_check(cells, alpha, dt, steps, outroot):
    rec, res = run(cells, alpha, dt, steps, outroot / "blowup_check")
    lines = [l for l in res.stderr.strip().splitlines() if l.strip()]
    blow = [l for l in lines if "blow-up" in l]
    rec.update(cells=cells, alpha=alpha, stderr_lines=lines,
               one_line=len(blow) == 1,
               names_step="at step" in (blow[0] if blow else ""),
               names_time_step="time step" in (blow[0] if blow else "")
               or "time_dt" in (blow[0] if blow else ""))
    return rec


def plot(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    ax = axes[0]
    colours = {16: "tab:blue", 32: "tab:orange", 64: "tab:green"}
    aa = np.geomspace(0.05, 1.2, 60)
    for cells, grp in result["grids"].items():
        cells = int(cells)
        col = colours.get(cells, "k")
        pts = [m for m in grp["map"] if m["alpha"] > 0]
        a = [m["alpha"] for m in pts]
        ax.errorbar(a, [m["dt_stable"] for m in pts],
                    yerr=[[0 for m in pts], [m["dt_unstable"] - m["dt_stable"] for m in pts]],
                    fmt="o", color=col, capsize=3, label=f"measured, {cells}² (Δx = {grp['h']:.3f})")
        cs, h = grp["c_s_max"], grp["h"]
        ax.plot(aa, [2.0 / omega_max_discrete(cs, x, h, 201) for x in aa], "-", color=col,
                lw=1, alpha=0.8)
        zero = [m for m in grp["map"] if m["alpha"] == 0]
        if zero:
            ax.axhline(zero[0]["dt_stable"], color=col, ls=":", lw=1)
    cs = np.mean([g["c_s_max"] for g in result["grids"].values()])
    ax.plot(aa, 4 * aa / cs, "k--", lw=1.2, label=f"4α/c_s (c_s,max ≈ {cs:.1f})")
    ax.plot(aa, 2 * aa / cs, "k-.", lw=1.0, label="2α/c_s")
    ax.plot([], [], "-", color="grey", lw=1, label="discrete prediction (grid symbols)")
    ax.plot([], [], ":", color="grey", lw=1, label="measured at α = 0")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("smoothing length α")
    ax.set_ylabel("largest stable Δt")
    ax.set_title(f"resting slice, {result['steps']} steps, Störmer–Verlet")
    ax.legend(fontsize=7)
    ax = axes[1]
    for cells, grp in result["grids"].items():
        cells = int(cells)
        pts = grp["map"]
        ax.plot([m["alpha"] / grp["h"] for m in pts],
                [m["dt_stable"] / m["dt_pred_continuum"] if m["alpha"] > 0 else np.nan
                 for m in pts], "o--", color=colours.get(cells, "k"), label=f"/ (4α/c_s), {cells}²")
        ax.plot([m["alpha"] / grp["h"] for m in pts],
                [m["dt_stable"] / m["dt_pred_discrete"] for m in pts], "s-",
                color=colours.get(cells, "k"), mfc="none", label=f"/ discrete, {cells}²")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xlabel("α / Δx")
    ax.set_ylabel("measured / predicted")
    ax.set_title("measured Δt_max over prediction")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--runs", type=int, default=8, help="runs per (cells, α)")
    ap.add_argument("--cells", type=int, nargs="+", default=[16, 32, 64])
    ap.add_argument("--alphas", type=float, nargs="+", default=[0.0, 0.1, 0.2, 0.4, 0.8])
    ap.add_argument("--out", default=str(ROOT / "output" / "stability_map"))
    ap.add_argument("--json", default=str(ROOT / "output" / "stability_map.json"))
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "stability_map.png"))
    ap.add_argument("--plot-only", action="store_true", help="redraw from the JSON")
    args = ap.parse_args()
    if args.plot_only:
        plot(json.loads(pathlib.Path(args.json).read_text()), pathlib.Path(args.figure))
        return
    outroot = pathlib.Path(args.out)
    outroot.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    result = dict(case=str(CASE.relative_to(ROOT)), steps=args.steps, runs_per_point=args.runs,
                  criterion=dict(energy_rel_error_max=ENERGY_BOUND, max_speed=SPEED_BOUND),
                  prediction="dt < 4 alpha / c_s,max (continuum, double smoothing); "
                             "2 alpha / c_s drawn for comparison; discrete: 2/omega_max with "
                             "B-spline and 5-point-Laplacian symbols",
                  grids={})
    for cells in args.cells:
        h = L / cells
        probe = outroot / f"c{cells}_probe"
        rec, _ = run(cells, 0.4, 1e-3, 1, probe)
        cs, zcs = sound_speed_max(probe)
        grp = dict(cells=cells, h=h, c_s_max=cs, z_of_c_s_max=zcs, map=[])
        print(f"cells {cells}: Δx = {h:.4f}, c_s,max = {cs:.3f} at z = {zcs:.3f}", flush=True)
        for alpha in args.alphas:
            pred_c = 4.0 * alpha / cs if alpha > 0 else None
            pred_d = 2.0 / omega_max_discrete(cs, alpha, h)
            lo, hi, hist = bisect(cells, alpha, pred_d, args.steps, args.runs, outroot)
            m = dict(alpha=alpha, alpha_over_h=alpha / h, dt_stable=lo, dt_unstable=hi,
                     dt_pred_continuum=pred_c, dt_pred_2alpha_cs=(2 * alpha / cs) if alpha else None,
                     dt_pred_discrete=pred_d, runs=hist)
            grp["map"].append(m)
            print(f"cells {cells} α {alpha}: stable Δt ≤ {lo:.5g} (unstable {hi:.5g}); "
                  f"4α/c_s = {pred_c if pred_c is None else round(pred_c, 5)}, "
                  f"discrete {pred_d:.5g}", flush=True)
        result["grids"][str(cells)] = grp
    # the blow-up message just above the stable Δt (32², α = 0.4)
    if 32 in args.cells and 0.4 in args.alphas:
        m = [x for x in result["grids"]["32"]["map"] if x["alpha"] == 0.4][0]
        result["blowup_check"] = blowup_check(32, 0.4, 1.25 * m["dt_unstable"], args.steps,
                                              outroot)
        print("blow-up check:", json.dumps(result["blowup_check"]), flush=True)
    result["compute_s"] = time.perf_counter() - t_start
    pathlib.Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    pathlib.Path(args.json).write_text(json.dumps(result, indent=2))
    plot(result, pathlib.Path(args.figure))
    print("\n| cells | Δx | c_s,max | α | α/Δx | Δt stable | Δt unstable | 4α/c_s | "
          "discrete pred. | stable/(4α/c_s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for grp in result["grids"].values():
        for m in grp["map"]:
            pc = m["dt_pred_continuum"]
            print(f"| {grp['cells']} | {grp['h']:.4f} | {grp['c_s_max']:.2f} | {m['alpha']} | "
                  f"{m['alpha_over_h']:.2f} | {m['dt_stable']:.4g} | {m['dt_unstable']:.4g} | "
                  f"{'—' if pc is None else f'{pc:.4g}'} | {m['dt_pred_discrete']:.4g} | "
                  f"{'—' if pc is None else format(m['dt_stable'] / pc, '.3f')} |")
    print(f"\ncompute: {result['compute_s']:.0f} s; wrote {args.json} and {args.figure}")


if __name__ == "__main__":
    main()
