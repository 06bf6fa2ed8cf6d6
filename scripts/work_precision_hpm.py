"""Work–precision study of the HPM conveyor belt (a benchmark, not a test; issue 9, item 4).

Runs cases/conveyor_belt_small.yaml (32², 14 464 particles, Q0 = 0.5) and
cases/conveyor_belt.yaml (the paper's 128², 239 104 particles, Q0 = 1) over

    dt        Δt with the default scheme (Störmer–Verlet, midpoint heating, mg smoother);
    split     heating splitting strang / lagged (and, small case only, RK4 — always Strang);
    smoother  -smoothing_solver fft / cholesky (exact solvers) against the default mg
              (CG + geometric MG, rtol 1e-10), and mg at -smoothing_rtol 1e-12 / 1e-8 (the
              mg tolerance turned out to set an error floor);
    alpha     the smoothing length α (smoothing.alpha);
    ppc       particles per cell: column.per_cell (lattice points per cell in x) and
              column.spacing (vertical spacing in units of Δz) together, (2, ½) → 4,
              (4, ¼) → 16 (the cases), (8, ⅛) → 64 particles per cell.

Physics is never changed to save time: every run goes to t = T = 30 with heating.period = 30
(the whole heating/cooling cycle of Fig. 3.2).  The paper-size set is made affordable by
choosing fewer Δt values (0.02, 0.01, 0.005 and the reference 0.0025) and by running the
splitting axes at two Δt (0.02, 0.01), the smoother axes at Δt = 0.01 only, and the α and ppc
axes at Δt = 0.02 (the cheapest stable Δt for α = 0.196: the stable limit is ≈ 0.026 there,
scripts/stability_map.py) — see SETS below.  The whole paper set is ≈ 30 min on one core.

Error measures, each against a reference of the same physical setting:

  * E_kin curve: max over the recorded times (every 0.2 time units, 151 records) of
    |E_kin(t) − E_kin,ref(t)| / max_t E_kin,ref (pointwise relative differences are undefined
    at t = 0, where E_kin = 0).
  * final velocity field: for the dt, split and smoother axes the particle set is the same
    (same lattice, same gids), so the error is the mass-weighted particle difference
    sqrt(Σ m |V − V_ref|²) / sqrt(Σ m |V_ref|²), matched by gid.  For the alpha and ppc axes
    the question is a different one (α changes the model, ppc the particle set): those runs
    are compared, on the velocity field binned on a common grid (mass-weighted mean velocity
    in bins of 2×2 grid cells; relative L2 norm weighted with the reference's bin masses),
    with the finest-resolved run of the axis: the smallest α, resp. the most particles per
    cell, at the axis' Δt.  Their Δt error is far smaller than the α / ppc differences (see
    the dt axis), so that reference is not refined in Δt.
  * The reference of the dt, split and smoother axes is the finest Δt (small: Δt = 0.00125 =
    0.01/8; paper: 0.0025 = 0.01/4, which cost 5 min; the error of Δt = 0.005 against it is
    biased low by ≈ (1/2)² = 25 % for a second-order scheme, of 0.01 by 6 %) with the exact
    FFT smoother and midpoint heating: the mg smoother at rtol 1e-10 is itself not exact, and
    its difference to fft shows up as an error floor of the mg runs.

Work: time_per_step_s × steps from summary.json (the stepping loop: no start-up, numba
compilation or output), and wall_time_s (the whole run).  Runs are sequential on one rank;
the machine is shared, timings vary by ±20 %.

    python scripts/work_precision_hpm.py [--quick] [--only small|paper] [--reuse]
--quick: the small case only, a reduced set (≈ 1 minute).  --reuse: keep runs whose
output directory already holds the same options (to redraw or resume).  Writes
output/work_precision_hpm.json and docs/figures/work_precision_hpm.png (with --quick:
output/work_precision_hpm_quick.json and output/work_precision_hpm_quick.png).
"""
import argparse
import json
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
T = 30.0
RECORD_DT = 0.2

# A run: dict(dt, alpha, per_cell, spacing, splitting, integrator, solver); None = the case's.
BASE = dict(alpha=None, per_cell=4, spacing=0.25, splitting="midpoint", integrator="verlet",
            solver="mg", rtol=None)  # rtol None: the case's smoothing.rtol (1e-10)

SETS = {
    "small": dict(
        case="cases/conveyor_belt_small.yaml", alpha0=0.3927,
        reference=dict(dt=0.00125, solver="fft"),
        axes={
            "dt": [dict(dt=d) for d in (0.04, 0.02, 0.01, 0.005, 0.0025)],
            "smoother fft": [dict(dt=d, solver="fft") for d in (0.04, 0.02, 0.01, 0.005, 0.0025)],
            "smoother cholesky": [dict(dt=d, solver="cholesky") for d in (0.02, 0.01, 0.005)],
            "mg rtol 1e-12": [dict(dt=d, rtol=1e-12) for d in (0.02, 0.01, 0.005)],
            "mg rtol 1e-8": [dict(dt=d, rtol=1e-8) for d in (0.01,)],
            "split strang": [dict(dt=d, splitting="strang") for d in (0.04, 0.02, 0.01, 0.005)],
            "split lagged": [dict(dt=d, splitting="lagged") for d in (0.04, 0.02, 0.01, 0.005)],
            "rk4 (strang)": [dict(dt=d, integrator="rk4", splitting="strang")
                             for d in (0.04, 0.02, 0.01)],
            "alpha": [dict(dt=0.01, alpha=a) for a in (0.19635, 0.3927, 0.589, 0.7854)],
            "ppc": [dict(dt=0.01, per_cell=n, spacing=s) for n, s in
                    ((2, 0.5), (4, 0.25), (8, 0.125))],
        }),
    "paper": dict(
        case="cases/conveyor_belt.yaml", alpha0=0.3927,
        reference=dict(dt=0.0025, solver="fft"),
        axes={
            "dt": [dict(dt=d) for d in (0.02, 0.01, 0.005)],
            "smoother fft": [dict(dt=0.01, solver="fft")],
            "smoother cholesky": [dict(dt=0.01, solver="cholesky")],
            "mg rtol 1e-12": [dict(dt=0.01, rtol=1e-12)],
            "split strang": [dict(dt=d, splitting="strang") for d in (0.02, 0.01)],
            "split lagged": [dict(dt=d, splitting="lagged") for d in (0.02, 0.01)],
            "alpha": [dict(dt=0.02, alpha=a) for a in (0.19635, 0.3927, 0.7854)],
            "ppc": [dict(dt=0.02, per_cell=n, spacing=s) for n, s in
                    ((2, 0.5), (4, 0.25), (8, 0.125))],
        }),
}
QUICK = dict(
    case="cases/conveyor_belt_small.yaml", alpha0=0.3927,
    reference=dict(dt=0.005, solver="fft"),
    axes={
        "dt": [dict(dt=d) for d in (0.02, 0.01)],
        "smoother fft": [dict(dt=0.02, solver="fft")],
        "smoother cholesky": [dict(dt=0.02, solver="cholesky")],
        "split strang": [dict(dt=0.02, splitting="strang")],
        "split lagged": [dict(dt=0.02, splitting="lagged")],
        "alpha": [dict(dt=0.02, alpha=a) for a in (0.19635, 0.3927, 0.7854)],
        "ppc": [dict(dt=0.02, per_cell=n, spacing=s) for n, s in ((2, 0.5), (4, 0.25))],
    })
MARKERS = {"dt": "o", "smoother fft": "D", "smoother cholesky": "x", "mg rtol 1e-12": "v",
           "mg rtol 1e-8": "<", "split strang": "s", "split lagged": "^", "rk4 (strang)": "p",
           "alpha": "*", "ppc": "h"}
COLOURS = {"dt": "tab:blue", "smoother fft": "tab:orange", "smoother cholesky": "tab:green",
           "mg rtol 1e-12": "tab:red", "mg rtol 1e-8": "tab:purple", "split strang": "tab:brown",
           "split lagged": "tab:pink", "rk4 (strang)": "tab:gray", "alpha": "tab:olive",
           "ppc": "tab:cyan"}
LABELS = {"dt": "Δt (SV, midpoint, mg rtol 1e-10)", "smoother fft": "Δt, fft smoother",
          "smoother cholesky": "Δt, cholesky smoother", "mg rtol 1e-12": "Δt, mg rtol 1e-12",
          "mg rtol 1e-8": "mg rtol 1e-8", "split strang": "Δt, strang heating",
          "split lagged": "Δt, lagged heating", "rk4 (strang)": "Δt, RK4 (strang)",
          "alpha": "α (vs smallest α, binned)", "ppc": "particles/cell (vs most, binned)"}


def full(spec, alpha0):
    s = dict(BASE, **spec)
    if s["alpha"] is None:
        s["alpha"] = alpha0
    return s


def key(s):
    return (f"dt{s['dt']:g}_a{s['alpha']:g}_n{s['per_cell']}_s{s['spacing']:g}_"
            f"{s['splitting']}_{s['integrator']}_{s['solver']}"
            + (f"_rtol{s['rtol']:g}" if s.get("rtol") is not None else ""))


def options(s):
    steps = int(round(T / s["dt"]))
    every = max(int(round(RECORD_DT / s["dt"])), 1)
    return ["-time_dt", f"{s['dt']:g}", "-time_steps", str(steps), "-heating_period", f"{T:g}",
            "-output_every", str(every), "-smoothing_alpha", f"{s['alpha']:g}",
            "-column_per_cell", str(s["per_cell"]), "-column_spacing", f"{s['spacing']:g}",
            "-heating_splitting", s["splitting"], "-integrator_name", s["integrator"],
            "-smoothing_solver", s["solver"]] + (
                ["-smoothing_rtol", f"{s['rtol']:g}"] if s.get("rtol") is not None else [])


def run(case, s, outroot, reuse):
    out = outroot / key(s)
    opts = options(s)
    stamp = out / "options.json"
    if reuse and stamp.exists() and json.loads(stamp.read_text()) == opts \
            and (out / "summary.json").exists():
        return out, json.loads((out / "summary.json").read_text()), None, "reused"
    if out.exists():
        shutil.rmtree(out)
    cmd = [sys.executable, "-m", "hpm_petsc", str(ROOT / case), "-output_dir", str(out),
           "-output_plots", "false", "-output_field_times", "[]", "-output_progress",
           "false"] + opts
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=ENV)
    elapsed = time.perf_counter() - t0
    if res.returncode not in (0, 3):
        raise SystemExit(f"work_precision_hpm: run {key(s)} failed (exit {res.returncode}): "
                         f"{res.stderr.strip()[-800:]}")
    stamp.write_text(json.dumps(opts))
    summary = json.loads((out / "summary.json").read_text())
    msg = res.stderr.strip().splitlines()[-1] if res.returncode == 3 else None
    return out, summary, msg, elapsed


def load(out):
    from hpm_petsc.io.diagnostics import read_diagnostics
    from hpm_petsc.io.state import read_particles
    d = read_diagnostics(out / "diagnostics.h5")
    p = read_particles(out / "particles_final.h5")
    return d, p


def ekin_error(d, dref):
    t, e = np.asarray(d["time"]), np.asarray(d["kinetic"])
    tr, er = np.asarray(dref["time"]), np.asarray(dref["kinetic"])
    common, i, j = np.intersect1d(np.round(t, 9), np.round(tr, 9), return_indices=True)
    if len(common) < 0.9 * len(tr):
        return None
    return float(np.max(np.abs(e[i] - er[j])) / np.max(er))


def gid_error(p, pref):
    if p["gid"].shape != pref["gid"].shape or not np.array_equal(p["gid"], pref["gid"]):
        return None
    m = pref["mass"].ravel()
    dv = np.sum((p["V"] - pref["V"]) ** 2, axis=1)
    return float(np.sqrt(np.dot(m, dv) / np.dot(m, np.sum(pref["V"] ** 2, axis=1))))


def binned(p, lower, upper, bins):
    X, V, m = p["X"], p["V"], p["mass"].ravel()
    idx = []
    for a in range(X.shape[1]):
        j = np.floor((X[:, a] - lower[a]) / (upper[a] - lower[a]) * bins[a]).astype(int)
        idx.append(np.clip(j, 0, bins[a] - 1))
    flat = np.ravel_multi_index(idx, bins)
    nb = int(np.prod(bins))
    M = np.bincount(flat, m, minlength=nb)
    P = np.stack([np.bincount(flat, m * V[:, c], minlength=nb) for c in range(V.shape[1])], 1)
    return M, P


def binned_error(p, pref, lower, upper, bins):
    M, P = binned(p, lower, upper, bins)
    Mr, Pr = binned(pref, lower, upper, bins)
    ok = (M > 0) & (Mr > 0)
    U = P[ok] / M[ok, None]
    Ur = Pr[ok] / Mr[ok, None]
    w = Mr[ok]
    return float(np.sqrt(np.dot(w, np.sum((U - Ur) ** 2, 1)) / np.dot(w, np.sum(Ur ** 2, 1))))


def study(name, cfg, outroot, reuse):
    import yaml
    case = yaml.safe_load((ROOT / cfg["case"]).read_text())
    lower, upper, cells = case["grid"]["lower"], case["grid"]["upper"], case["grid"]["cells"]
    bins = [max(c // 2, 1) for c in cells]
    outroot = outroot / name
    outroot.mkdir(parents=True, exist_ok=True)
    alpha0 = cfg["alpha0"]
    done = {}

    def get(spec):
        s = full(spec, alpha0)
        k = key(s)
        if k not in done:
            out, summ, msg, elapsed = run(cfg["case"], s, outroot, reuse)
            done[k] = (s, out, summ, msg, elapsed)
            st = summ.get("status")
            print(f"[{name}] {k}: {st}, {summ.get('time_per_step_s', 0) * 1e3:.2f} ms/step, "
                  f"wall {summ.get('wall_time_s', 0):.1f} s", flush=True)
        return done[k]

    ref = get(cfg["reference"])
    ref_d, ref_p = load(ref[1])
    rows = []
    for axis, specs in cfg["axes"].items():
        resolved = [full(sp, alpha0) for sp in specs]
        if axis == "alpha":
            axis_ref = get(min(specs, key=lambda sp: full(sp, alpha0)["alpha"]))
        elif axis == "ppc":
            axis_ref = get(max(specs, key=lambda sp: sp["per_cell"] / sp["spacing"]))
        else:
            axis_ref = ref
        if axis in ("alpha", "ppc"):
            a_d, a_p = load(axis_ref[1])
        else:
            a_d, a_p = ref_d, ref_p
        for sp, s in zip(specs, resolved):
            s, out, summ, msg, elapsed = get(sp)
            steps = int(round(T / s["dt"]))
            row = dict(axis=axis, **s, steps=steps, status=summ.get("status"),
                       particles=summ.get("particles"),
                       time_per_step_s=summ.get("time_per_step_s"),
                       step_time_s=(summ.get("time_per_step_s") or 0.0) * steps,
                       wall_time_s=summ.get("wall_time_s"),
                       energy_rel_error_max=summ.get("energy_rel_error_max"),
                       kinetic_energy_max=summ.get("kinetic_energy_max"),
                       kinetic_return=summ.get("kinetic_return"),
                       reference=key(axis_ref[0]), is_reference=key(s) == key(axis_ref[0]))
            if msg:
                row["message"] = msg
            if summ.get("status") == "ok":
                d, p = load(out)
                row["ekin_error"] = ekin_error(d, a_d)
                row["velocity_error_gid"] = gid_error(p, a_p)
                row["velocity_error_binned"] = binned_error(p, a_p, lower, upper, bins)
                row["velocity_error"] = (row["velocity_error_binned"] if axis in ("alpha", "ppc")
                                         else row["velocity_error_gid"])
                row["velocity_error_kind"] = ("binned on %dx%d" % tuple(bins)
                                              if axis in ("alpha", "ppc") else "by gid")
            rows.append(row)
    refrow = ref[2]
    return dict(case=cfg["case"], T=T, record_every=RECORD_DT, bins=bins,
                reference=dict(key=key(ref[0]), **ref[0],
                               time_per_step_s=refrow.get("time_per_step_s"),
                               wall_time_s=refrow.get("wall_time_s"),
                               kinetic_energy_max=refrow.get("kinetic_energy_max"),
                               kinetic_return=refrow.get("kinetic_return")),
                runs=rows,
                compute_s=sum((v[2].get("wall_time_s") or 0.0) for v in done.values()))


def plot(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(result["studies"])
    fig, axes = plt.subplots(len(names), 2, figsize=(11, 4.2 * len(names)), squeeze=False)
    for r, name in enumerate(names):
        st = result["studies"][name]
        for c, (field, label) in enumerate((("ekin_error", "E_kin(t) curve error"),
                                            ("velocity_error", "final velocity error"))):
            ax = axes[r][c]
            for axis in dict.fromkeys(x["axis"] for x in st["runs"]):
                pts = [x for x in st["runs"] if x["axis"] == axis and x.get(field)
                       and x[field] > 0]
                if not pts:
                    continue
                pts.sort(key=lambda x: x["alpha"] if axis == "alpha" else
                         x["per_cell"] / x["spacing"] if axis == "ppc" else -x["dt"])
                mk = MARKERS.get(axis, "o")
                line, = ax.plot([x["step_time_s"] for x in pts], [x[field] for x in pts],
                                ls="-" if axis not in ("alpha", "ppc") else ":", marker=mk,
                                mfc="none" if mk not in ("x",) else None,
                                color=COLOURS.get(axis),
                                label=LABELS.get(axis, axis))
                for x in pts:
                    tag = {"alpha": f"α={x['alpha']:.3g}",
                           "ppc": f"{int(round(x['per_cell'] / x['spacing']))}/cell"}.get(
                        axis, f"{x['dt']:g}")
                    ax.annotate(tag, (x["step_time_s"], x[field]), fontsize=6,
                                textcoords="offset points", xytext=(3, 3),
                                color=line.get_color())
            blow = [x for x in st["runs"] if x["status"] != "ok"]
            if blow:
                ax.text(0.02, 0.02, "blow-up: " + ", ".join(f"{x['axis']} Δt={x['dt']:g}"
                                                          for x in blow),
                        transform=ax.transAxes, fontsize=7)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("time stepping [s] (time_per_step × steps, 1 rank)")
            kind = "vs reference" if c == 0 else "by gid (α, ppc: binned)"
            ax.set_ylabel(f"{label} {kind}")
            ref = st["reference"]
            ax.set_title(f"{name}: {st['case'].split('/')[-1]}, T = {st['T']:g}; "
                         f"ref Δt = {ref['dt']:g} {ref['solver']}", fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)


def table(result):
    lines = []
    for name, st in result["studies"].items():
        ref = st["reference"]
        lines.append(f"\n{name} ({st['case']}, T = {st['T']:g}; reference Δt = {ref['dt']:g}, "
                     f"{ref['solver']}, {ref['time_per_step_s'] * 1e3:.1f} ms/step)\n")
        lines.append("| axis | Δt | α | ppc | splitting | integrator | smoother | status | "
                     "ms/step | stepping [s] | E_kin-curve err | velocity err | kind |")
        lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for x in st["runs"]:
            f = lambda v: "—" if v is None else f"{v:.2e}"
            lines.append(
                f"| {x['axis']} | {x['dt']:g} | {x['alpha']:g} | "
                f"{int(round(x['per_cell'] / x['spacing']))} | {x['splitting']} | "
                f"{x['integrator']} | {x['solver']}"
                f"{' rtol %g' % x['rtol'] if x.get('rtol') else ''} | {x['status']} | "
                f"{(x['time_per_step_s'] or 0) * 1e3:.2f} | {x['step_time_s']:.1f} | "
                f"{'ref' if x['is_reference'] else f(x.get('ekin_error'))} | "
                f"{'ref' if x['is_reference'] else f(x.get('velocity_error'))} | "
                f"{x.get('velocity_error_kind', '')} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small case only, < 2 minutes")
    ap.add_argument("--only", choices=list(SETS), help="run one of the two sets")
    ap.add_argument("--reuse", action="store_true", help="reuse runs with the same options")
    ap.add_argument("--plot-only", action="store_true", help="redraw the figure from the JSON")
    ap.add_argument("--out", default=str(ROOT / "output" / "work_precision_hpm"))
    ap.add_argument("--json", default=None)
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "work_precision_hpm.png"))
    args = ap.parse_args()
    t0 = time.perf_counter()
    if args.quick:
        sets = {"small (quick)": QUICK}
        jpath = pathlib.Path(args.json or ROOT / "output" / "work_precision_hpm_quick.json")
        figure = ROOT / "output" / "work_precision_hpm_quick.png"
    else:
        sets = {k: v for k, v in SETS.items() if args.only in (None, k)}
        jpath = pathlib.Path(args.json or ROOT / "output" / "work_precision_hpm.json")
        figure = pathlib.Path(args.figure)
    if args.plot_only:
        result = json.loads(jpath.read_text())
        plot(result, figure)
        print(table(result))
        return
    result = dict(studies={})
    if jpath.exists() and args.only:  # keep the other set's results
        result = json.loads(jpath.read_text())
    outroot = pathlib.Path(args.out) / ("quick" if args.quick else "")
    for name, cfg in sets.items():
        result["studies"][name] = study(name.split()[0], cfg, outroot, args.reuse)
        result["studies"][name]["elapsed_s"] = time.perf_counter() - t0
        jpath.parent.mkdir(parents=True, exist_ok=True)
        jpath.write_text(json.dumps(result, indent=2))
    plot(result, figure)
    print(table(result))
    print(f"\nelapsed {time.perf_counter() - t0:.0f} s; wrote {jpath} and {figure}")


if __name__ == "__main__":
    main()
