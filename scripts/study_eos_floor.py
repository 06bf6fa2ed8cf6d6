"""The floor of E_os/ω's max deviation under dθ/dt = Q: what sets it, and E_os/ω's 1/T slope
once it is lowered (issue 8, acceptance 2; a study, not a test — docs/adiabatic_balance.md §2).

study_eos.py's theta series (128 cells, a = 0.06) finds E_os/ω's max deviation during the ramp
falling like T^−0.3 over T = 400 … 3200 while the action I falls like 1/T: E_os/ω departs from
I by an amount that depends on where Z_eq is, nearly not on T.  This script runs the same case
(cases/column_probe_theta_heating.yaml, sin² ramps, Q0·T/2 = 2.3) on finer grids and at smaller
amplitudes:

    floor   T = 800: the largest |(E_os/ω)/I ÷ its start − 1| during the ramp (nearly
            independent of T: a function of Z_eq and the amplitude), on 128, 256 and 512
            cells at a = 0.02 and 0.06 (and 0.005, 0.01, 0.03 on 256, 0.01 on 512 and
            1024): the grid's part and the finite-amplitude part; and the same with
            ω_orbit, the orbit's own frequency (diagnostics/buoyancy.py), in place of ω at
            Z_eq;
    slope   a = 0.02 on 256 cells (T = 400 … 3200) and 512 cells (T = 400 … 6400), and
            a = 0.01 on 512 cells (T = 400 … 6400) and 1024 cells (T = 400 … 3200):
            E_os/ω's max deviation and its ln-ln slope against T over T = 400 … 3200,
            800 … 3200 (three ramp lengths), 800 … 6400, 1600 … 6400 and 400 … 6400, with
            the local slopes; and the same for E_c/ω_orbit, E_os about the orbit's
            lag-corrected centre over ω_orbit, and E_c/ω, the same with ω at Z_eq
            (studies/eos.py); and the orbit's lag itself (lag_components: E_os's part at
            ω in phase with Z − Z_eq against the −Z̈_eq a/(ω_orbit J₀) it predicts, and
            what remains about the centre Z_c) for every run;
    continuum  the same ramps for the probe without the grid (studies/eos.py continuum_probe,
            RK4 in the column's π⁰ = 10 + 1/Z²): what the measures give with no spline; and,
            gridless only, a = 0.005 and 0.0025 at T = 1600 … 25600: where E_os/ω as first
            measured (ω at Z_eq, about Z_eq) would fall as 1/T with no grid at all;
    smoothed  the column smoothed (smoothing.alpha = 0.01, solver fft), which removes its
            round-off noise (docs/column.md; scripts/study_column_noise.py) and leaves the
            resting field the probe sees unchanged (the balance correction): the floor on
            1024 cells at a = 0.01 (T = 800), and E_os/ω as (3.17) writes it (ω at Z_eq,
            about Z_eq) on 2048 cells at a = 0.009, T = 3200, 6400 and 12800 — the window
            where the gridless probe's local slopes are both in 0.8–1.2 — with its fit and
            local slopes over those three ramp lengths.

Δt is the acoustic limit's: 0.005, 0.0025, 0.00125 and 0.000625 on 128, 256, 512 and 1024
cells; the smoothed runs take 0.000625 on 1024 cells (as the unsmoothed) and 0.00125 on 2048
(the probe's: Störmer–Verlet's E_os error (ωΔt)²/4 is 1.2e-6 there).

    python scripts/study_eos_floor.py [--quick] [--reuse] [--jobs N]
29 runs, ≈ 6.8 h of run time as recorded, ≈ 3.5 h with --jobs 2 (the smoothed T = 12800
run on 2048 cells alone ≈ 95 min; the 25 unsmoothed runs were timed with the generic 1D
kernels, before kernels/cubic1d.py), and ≈ 80 s of the gridless probe;
--quick: 128 cells, T = 100 and 200 (≈ 1 min).  Writes output/study_eos_floor[_quick].json and
docs/figures/adiabatic_eos_floor.png (--quick: output/study_eos_floor_quick.png).
"""
import concurrent.futures
import json
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from hpm_petsc.studies.eos import (  # noqa: E402
    continuum_probe, loglog_slope, probe_response, probe_run, ramp_options)
from hpm_petsc.studies.runs import (  # noqa: E402
    save_figure, singleton_env, study_arguments)

ENV = singleton_env()
CASE = "cases/column_probe_theta_heating.yaml"
Q_INT = 2.3  # Q0·∫s dt: the probe's θ 0.5 → 2.8 for every ramp
AFTER = 50.0
RECORD = 0.05
DT = {128: 0.005, 256: 0.0025, 512: 0.00125, 1024: 0.000625}  # the acoustic limit on each grid
# the smoothed column (smoothing.alpha = ALPHA): its round-off noise damped and its acoustic
# limit raised, Δt is the probe's (Störmer–Verlet's E_os error (ωΔt)²/4 ≤ 1.2e-6 at 0.00125)
ALPHA = 0.01
SMOOTHED_DT = {1024: 0.000625, 2048: 0.00125}
PROFILE = "sin2"
FITTED = ("J_max_dev", "I_max_dev", "J_osc_max", "J_orbit_max_dev", "J_centred_max_dev",
          "J_centred_local_max_dev")
SETS = {"full": dict(floor_T=800.0, floor=((128, 0.02), (128, 0.06), (256, 0.005), (256, 0.01),
                                           (256, 0.02), (256, 0.03), (256, 0.06), (512, 0.01),
                                           (512, 0.02), (512, 0.06), (1024, 0.01)),
                     slope=((256, 0.02, (400.0, 800.0, 1600.0, 3200.0)),
                            (512, 0.02, (400.0, 800.0, 1600.0, 3200.0, 6400.0)),
                            (512, 0.01, (400.0, 800.0, 1600.0, 3200.0, 6400.0)),
                            (1024, 0.01, (400.0, 800.0, 1600.0, 3200.0))),
                     windows=((400.0, 3200.0), (800.0, 3200.0), (800.0, 6400.0), (1600.0, 6400.0),
                              (400.0, 6400.0)),
                     gridless=((0.005, (1600.0, 3200.0, 6400.0, 12800.0, 25600.0)),
                               (0.0025, (1600.0, 3200.0, 6400.0, 12800.0, 25600.0))),
                     smoothed_floor=((1024, 0.01),),
                     smoothed=((2048, 0.009, (3200.0, 6400.0, 12800.0)),),
                     smoothed_windows=((3200.0, 12800.0),)),
        "quick": dict(floor_T=100.0, floor=((128, 0.06),), slope=((128, 0.06, (100.0, 200.0)),),
                      windows=((100.0, 200.0),), gridless=(), smoothed_floor=((128, 0.06),),
                      smoothed=(), smoothed_windows=())}


def key(s):
    k = f"c{s['cells']}_dt{s['dt']:g}_a{s['dz']:g}_{PROFILE}_T{s['T']:g}"
    return k + (f"_alpha{s['alpha']:g}" if s.get("alpha") else "")


def options(s):
    opts = ramp_options(PROFILE, s["T"], s["dt"], Q_INT, AFTER, RECORD, 20) + [
        "-grid_cells", f"[{s['cells']}]", "-probes", f"[{{z: 1.0, dz: {s['dz']:g}}}]"]
    if s.get("alpha"):
        opts += ["-smoothing_alpha", f"{s['alpha']:g}", "-smoothing_solver", "fft"]
    return opts


def run_one(s, outroot, reuse):
    r = probe_run([sys.executable, "-m", "hpm_petsc", ROOT / CASE, "-output_plots", "false",
                   "-output_progress", "false"], outroot / key(s), options(s), reuse, s["T"],
                  ENV, ROOT)
    return s, r


def specs_of(cfg):
    specs = {}
    for cells, a in cfg["floor"]:
        s = dict(cells=cells, dt=DT[cells], dz=a, T=cfg["floor_T"])
        specs[key(s)] = s
    for cells, a, Ts in cfg["slope"]:
        for T in Ts:
            s = dict(cells=cells, dt=DT[cells], dz=a, T=T)
            specs[key(s)] = s
    for cells, a in cfg["smoothed_floor"]:
        s = dict(cells=cells, dt=SMOOTHED_DT.get(cells, DT.get(cells)), dz=a, T=cfg["floor_T"],
                 alpha=ALPHA)
        specs[key(s)] = s
    for cells, a, Ts in cfg["smoothed"]:
        for T in Ts:
            s = dict(cells=cells, dt=SMOOTHED_DT[cells], dz=a, T=T, alpha=ALPHA)
            specs[key(s)] = s
    return sorted(specs.values(), key=lambda s: -s["T"] / s["dt"] * s["cells"])  # longest first


def series_rows(rows, cells, a, Ts, alpha=0.0):
    """The rows of one slope series (cells None for the continuum's rows; alpha: the smoothed
    column's), in the rows' order (main sorts both lists by T within each series)."""
    return [r for r in rows if r.get("cells") == cells and r["dz"] == a and r["T"] in Ts
            and r.get("alpha", 0.0) == alpha]


def gridless_series(cfg):
    """(a, Ts) of the continuum probe's slope series: each grid series' and the gridless ones,
    the longest T range of each a."""
    longest = {}
    for a, Ts in [(a, Ts) for _, a, Ts in cfg["slope"] + cfg["smoothed"]] + list(cfg["gridless"]):
        if len(Ts) > len(longest.get(a, ())):
            longest[a] = tuple(Ts)
    return sorted(longest.items())


def main(argv=None):
    args = study_arguments(__doc__, argv)
    cfg = SETS["quick" if args.quick else "full"]
    suffix = "_quick" if args.quick else ""
    outroot = ROOT / "output" / f"study_eos_floor{suffix}"
    outroot.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = []
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        for s, r in pool.map(lambda s: run_one(s, outroot, args.reuse), specs_of(cfg)):
            rows.append(dict(s, **r))
            if r["omega_orbit_failed"] > 0:
                print(f"  {key(s)}: ω_orbit failed at {r['omega_orbit_failed']} records "
                      "(its measures are NaN)", flush=True)
            print(f"  {key(s):32s} J max dev {r['J_max_dev']:.3e}  I max dev "
                  f"{r['I_max_dev']:.3e}  (E_os/ω)/I max dev {r['J_over_I_max_dev']:.3e} "
                  f"({r['seconds']:.0f} s{', reused' if r['reused'] else ''})", flush=True)
    rows.sort(key=lambda r: (r.get("alpha", 0.0), r["cells"], r["dz"], r["T"]))
    fits = {}
    for series, windows, alpha, tag in ((cfg["slope"], cfg["windows"], 0.0, ""),
                                        (cfg["smoothed"], cfg["smoothed_windows"], ALPHA,
                                         f"_alpha{ALPHA:g}")):
        for cells, a, Ts in series:
            sel = series_rows(rows, cells, a, Ts, alpha)
            for lo, hi in windows:
                win = [r for r in sel if lo <= r["T"] <= hi]
                if len(win) < 2 or win[-1]["T"] != hi:
                    continue
                fits[f"c{cells}_a{a:g}_T{lo:g}-{hi:g}{tag}"] = {
                    name: loglog_slope([r["T"] for r in win], [r[name] for r in win])
                    for name in FITTED if all(np.isfinite(r[name]) for r in win)}
    continuum = []
    for a, T in sorted({(a, T) for _, a, Ts in cfg["slope"] + cfg["smoothed"] for T in Ts}
                       | {(a, cfg["floor_T"]) for _, a in cfg["floor"] + cfg["smoothed_floor"]}
                       | {(a, T) for a, Ts in cfg["gridless"] for T in Ts}):
        continuum.append(dict(dz=a, T=T, **probe_response(
            continuum_probe(T, a, q_int=Q_INT, after=AFTER, record=RECORD), T)))
    for a, Ts in gridless_series(cfg):
        win = series_rows(continuum, None, a, Ts)
        fits[f"continuum_a{a:g}_T{Ts[0]:g}-{Ts[-1]:g}"] = {name: loglog_slope([r["T"] for r in win],
                                                       [r[name] for r in win])
                                     for name in FITTED}
    result = dict(case=CASE, profile=PROFILE, rows=rows, continuum=continuum, fits=fits,
                  limit=0.1 * min(abs(r["E_os_change"]) for r in rows),
                  wall_time_s=time.perf_counter() - t0,
                  run_time_s=sum(r["seconds"] for r in rows))
    report(result, cfg)
    out_json = ROOT / "output" / f"study_eos_floor{suffix}.json"
    out_json.write_text(json.dumps(result, indent=1))
    fig = (ROOT / "output" / "study_eos_floor_quick.png" if args.quick
           else ROOT / "docs" / "figures" / "adiabatic_eos_floor.png")
    figure(result, cfg, fig)
    print(f"wrote {out_json.relative_to(ROOT)} and {fig.relative_to(ROOT)} "
          f"({result['wall_time_s']:.0f} s; the runs' own time {result['run_time_s']:.0f} s)")
    return result


def report(result, cfg):
    print(f"\n{'cells':>5s} {'α':>5s} {'dt':>7s} {'a':>5s} {'T':>6s} {'Δω/ω':>8s} {'ΔE_os/E':>8s} "
          f"{'J maxdev':>9s} {'J osc':>9s} {'I maxdev':>9s} {'ratio dev':>9s} {'ratio net':>9s} "
          f"{'I net':>9s} {'orb/I dev':>9s} {'orb dev':>9s} {'centred':>9s}")
    for r in result["rows"]:
        print(f"{r['cells']:5d} {r.get('alpha', 0.0):5.3f} {r['dt']:7.5f} {r['dz']:5.3f} "
              f"{r['T']:6.0f} {r['omega_change']:+8.4f} {r['E_os_change']:+8.4f} "
              f"{r['J_max_dev']:9.3e} {r['J_osc_max']:9.3e} {r['I_max_dev']:9.3e} "
              f"{r['J_over_I_max_dev']:9.3e} "
              f"{r['J_over_I_net']:+9.2e} {r['I_net']:+9.2e} {r['J_orbit_over_I_max_dev']:9.3e} "
              f"{r['J_orbit_max_dev']:9.3e} {r['J_centred_max_dev']:9.3e}")
    print(f"\nlimit (1/10 of |ΔE_os/E_os|): {result['limit']:.4f}")
    print("slopes of ln(max dev) against ln T (R²):")
    for k, f in result["fits"].items():
        print(f"  {k:24s} " + "  ".join(
            f"{n} {f[n]['slope']:+.3f} ({f[n]['r2']:.3f})" for n in f))
    print("\nthe continuum probe (hpm_petsc.studies.eos.continuum_probe: no grid, RK4):")
    for r in result["continuum"]:
        print(f"  a {r['dz']:5.3f} T {r['T']:6.0f}  E_os/ω {r['J_max_dev']:9.3e}  I {r['I_max_dev']:9.3e}"
              f"  (E_os/ω)/I {r['J_over_I_max_dev']:9.3e}  centred {r['J_centred_max_dev']:9.3e}")
    print("\nthe orbit's lag (studies/eos.py lag_components: E_os's part at ω in phase with"
          "\nZ − Z_eq, largest over t = T/8 … 7T/8; predicted −Z̈_eq a/(ω_orbit J₀); about Z_c what"
          " E_c leaves):")
    for label, sel in (("grid", result["rows"]), ("no grid", result["continuum"])):
        for r in sel:
            cells = (f"c{r['cells']}" + ("s" if r.get("alpha") else "")) if "cells" in r else "  -"
            print(f"  {label:7s} {cells:>4s} a {r['dz']:6.4f} T {r['T']:6.0f}  predicted "
                  f"{r['lag_predicted_max']:9.3e}  about Z_eq {r['lag_about_eq_max']:9.3e} "
                  f"(worst ratio − 1 {r['lag_eq_vs_predicted']:+.1e})  about Z_c "
                  f"{r['lag_about_centre_max']:9.3e}")
    print("local slopes (one doubling of T to the next):")
    series = [(f"c{cells}_a{a:g}", series_rows(result["rows"], cells, a, Ts))
              for cells, a, Ts in cfg["slope"]]
    series += [(f"c{cells}_a{a:g}_alpha{ALPHA:g}",
                series_rows(result["rows"], cells, a, Ts, ALPHA))
               for cells, a, Ts in cfg["smoothed"]]
    series += [(f"continuum_a{a:g}_T{Ts[0]:g}-{Ts[-1]:g}",
                series_rows(result["continuum"], None, a, Ts))
               for a, Ts in gridless_series(cfg)]
    for label, sel in series:
        for name in FITTED:
            y = [r[name] for r in sel]
            if len(y) > 1 and all(np.isfinite(y)):
                loc = np.diff(np.log(y)) / np.diff(np.log([r["T"] for r in sel]))
                print(f"  {label:28s} {name:18s} " + " ".join(f"{v:+.2f}" for v in loc))


def figure(result, cfg, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3 if cfg["smoothed"] else 2,
                           figsize=(16, 4.4) if cfg["smoothed"] else (11, 4.2))
    fl = [r for r in result["rows"] if r["T"] == cfg["floor_T"] and not r.get("alpha")
          and (r["cells"], r["dz"]) in set(map(tuple, cfg["floor"]))]
    sm = sorted((r for r in result["rows"] if r["T"] == cfg["floor_T"] and r.get("alpha")),
                key=lambda r: (r["dz"], r["cells"]))
    for a in sorted({r["dz"] for r in sm}):
        sel = [r for r in sm if r["dz"] == a]
        ax[0].loglog([3.0 / r["cells"] for r in sel], [r["J_over_I_max_dev"] for r in sel],
                     "D-", color="C9", ms=7,
                     label=f"ω at Z_eq, smoothed (α = {ALPHA:g}), a = {a:g}")
    for a in sorted({r["dz"] for r in fl}):
        sel = sorted((r for r in fl if r["dz"] == a), key=lambda r: r["cells"])
        ln, = ax[0].loglog([3.0 / r["cells"] for r in sel], [r["J_over_I_max_dev"] for r in sel],
                           "o-", label=f"ω at Z_eq, a = {a:g}")
        orb = [r for r in sel if np.isfinite(r["J_orbit_over_I_max_dev"])]
        if orb:
            ax[0].loglog([3.0 / r["cells"] for r in orb], [r["J_orbit_over_I_max_dev"] for r in orb],
                         "x--", color=ln.get_color(), label=f"ω_orbit, a = {a:g}")
        cont = [r for r in result["continuum"] if r["dz"] == a and r["T"] == cfg["floor_T"]]
        if cont:
            ax[0].axhline(cont[0]["J_over_I_max_dev"], color=ln.get_color(), lw=0.6, ls=":")
    full = max({r["dz"] for r in fl}, key=lambda a: (sum(r["dz"] == a for r in fl), -a))
    ref0 = sorted((r for r in fl if r["dz"] == full), key=lambda r: r["cells"])
    dz = np.array([3.0 / r["cells"] for r in ref0])
    ax[0].loglog(dz, ref0[-1]["J_over_I_max_dev"] * (dz / dz[-1]) ** 2, "k:", label="∝ Δz²")
    ax[0].set_xlabel("Δz")
    ax[0].set_ylabel("max |(E_os/ω)/I ÷ start − 1|  (o: ω at Z_eq, x: ω_orbit)")
    ax[0].set_title(f"the floor of E_os/ω (T = {cfg['floor_T']:g}; dotted: no grid)")
    ax[0].legend(fontsize=7)
    longest = max(len(Ts) for _, _, Ts in cfg["slope"])
    top, a_top, _ = [s for s in cfg["slope"] if len(s[2]) == longest][-1]
    for cells, a, Ts in cfg["slope"]:
        if cells > top and a == a_top:  # a finer grid over fewer T: E_c with ω at Z_eq
            sel = series_rows(result["rows"], cells, a, Ts)
            ax[1].loglog([r["T"] for r in sel], [r["J_centred_local_max_dev"] for r in sel],
                         "s-", color="C3", lw=1.2,
                         label=f"E_c/ω (ω at Z_eq, about the centre), {cells} cells, a = {a:g}")
            ax[1].loglog([r["T"] for r in sel], [r["J_max_dev"] for r in sel], "o:",
                         color="C3", lw=0.8, label=f"E_os/ω, {cells} cells, a = {a:g}")
        if (cells, a) != (top, a_top):  # the longest series (all are in the JSON and report)
            continue
        sel = series_rows(result["rows"], cells, a, Ts)
        T = [r["T"] for r in sel]
        ln, = ax[1].loglog(T, [r["J_max_dev"] for r in sel], "o-",
                           label=f"E_os/ω (ω at Z_eq, about Z_eq), {cells} cells, a = {a:g}")
        fT = min(sel, key=lambda r: abs(r["T"] - cfg["floor_T"]))
        ax[1].axhline(fT["J_over_I_max_dev"], color=ln.get_color(), lw=0.6, ls="--",
                      label=f"its floor, (E_os/ω)/I at T = {fT['T']:g}")
        if all(np.isfinite(r["J_centred_max_dev"]) for r in sel):
            ax[1].loglog(T, [r["J_centred_max_dev"] for r in sel], "^-", color=ln.get_color(),
                         lw=1.6, label=f"E_c/ω_orbit (about the orbit's centre), a = {a:g}")
            ax[1].axhline(fT["J_orbit_over_I_max_dev"], color=ln.get_color(), lw=0.6, ls="-.",
                          label=f"its floor, (E_os/ω_orbit)/I at T = {fT['T']:g}")
    cells, a, Ts = [s for s in cfg["slope"] if (s[0], s[1]) == (top, a_top)][0]
    T = np.array(Ts)
    ref = [r for r in result["rows"] if (r["cells"], r["dz"], r["T"]) == (cells, a, Ts[1])]
    name = "J_centred_max_dev" if np.isfinite(ref[0]["J_centred_max_dev"]) else "J_max_dev"
    cont = [r for r in result["continuum"] if r["dz"] == a]
    ax[1].loglog([r["T"] for r in cont], [r["J_centred_max_dev"] for r in cont], "k-", lw=0.8,
                 label=f"centred, continuum probe, a = {a:g}")
    ax[1].loglog(T, ref[0][name] * Ts[1] / T, "k:", label="∝ 1/T")
    ax[1].set_xlabel("ramp length T")
    ax[1].set_ylabel("max deviation from the start during the ramp")
    ax[1].set_title("max deviation during the ramp (sin²)")
    ax[1].legend(fontsize=6)
    for cells, a, Ts in cfg["smoothed"]:
        sel = series_rows(result["rows"], cells, a, Ts, ALPHA)
        T = np.array([r["T"] for r in sel])
        ax[2].loglog(T, [r["J_max_dev"] for r in sel], "D-", color="C4", ms=6,
                     label=f"E_os/ω (3.17): ω at Z_eq, about Z_eq; {cells} cells, α = {ALPHA:g}")
        ax[2].loglog(T, [r["J_centred_local_max_dev"] for r in sel], "s--", color="C4", lw=0.8,
                     label="E_c/ω (about the orbit's centre), same runs")
        cont = sorted((r for r in result["continuum"] if r["dz"] == a and r["T"] >= T[0] / 2),
                      key=lambda r: r["T"])
        ax[2].loglog([r["T"] for r in cont], [r["J_max_dev"] for r in cont], "k-", lw=0.8,
                     label=f"E_os/ω, continuum probe, a = {a:g}")
        ax[2].axhline(cont[0]["J_over_I_max_dev"], color="k", lw=0.6, ls="-.",
                      label="its amplitude offset, (E_os/ω)/I (no grid)")
        ax[2].loglog(T, sel[1]["J_max_dev"] * T[1] / T, "k:", label="∝ 1/T")
        ax[2].set_xlabel("ramp length T")
        ax[2].set_ylabel("max |E_os/ω ÷ start − 1| during the ramp")
        ax[2].set_title(f"E_os/ω as (3.17) writes it, smoothed column, a = {a:g}")
        ax[2].legend(fontsize=6)
    save_figure(fig, path)


if __name__ == "__main__":
    main()
