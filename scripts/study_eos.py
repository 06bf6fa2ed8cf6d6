"""E_os/ω under slow heating: the probe oscillator of §3.2.3 (3.17) in the HPM column
(issue 8, acceptance 2; a study, not a test — docs/adiabatic_balance.md gives the results).

Two series, each a massless probe displaced by a = 0.06 from its equilibrium at z = 1 in the
§3.2.4 column at rest, heated alone (heating.targets: probes) with a spatially uniform Q over
a ramp of length T, the same heat for every T and profile (Q0 = Q_int/(T ∫s)); its θ rises
0.5 → 2.8, its equilibrium from z = 1 to ≈ 1.77 and ω falls by 25 %:

    exner   cases/column_probe_heating.yaml: dθ/dt = Q/π* (3.7), the paper's heating;
            64 cells, Δt = 0.01.  The parcel is heated more at the top of its orbit:
            E_os/ω changes by π*(Z_eq,end)/π*(Z_eq,0) − 1 however slow the ramp, and
            I_π = I/π*(Z_eq) is the invariant (hpm_petsc/studies/eos.py).
    theta   cases/column_probe_theta_heating.yaml: dθ/dt = Q (heating.rate: theta), θ a slow
            parameter of the orbit, the picture behind the paper's E_os/ω; 128 cells,
            Δt = 0.005.  E_os/ω and the orbit's action I, of which it is the small-amplitude
            form, are the invariants.

Per run (hpm_petsc/studies/eos.py): the changes of E_os and ω over the ramp; for J = E_os/ω,
J_π = J/π*(Z_eq), I and I_π = I/π*(Z_eq): the max deviation during the ramp, the net change
after it (mean over the 50 time units after T, ≈ 10 periods), the oscillation about the
one-period mean.  Sweep: T = 100 … 3200 with sin² and with the C∞ bump (probes recorded
every 0.05 time units, ≈ 70 per period); every ramp with T ≤ 800 also at Δt/2, for the Δt
error and the net change extrapolated to Δt → 0 (Störmer–Verlet's O(Δt²) error of the
action, (4 net(Δt/2) − net(Δt))/3); the amplitudes 0.01 and 0.03 at T = 400.  Slopes of
ln max-dev against ln T.

    python scripts/study_eos.py [--quick] [--reuse] [--jobs N]
--quick: T = 50, 100, 200 with sin² only, Δt/2 only at T = 50 (≈ 2 min).  Writes
output/study_eos[_quick].json, docs/figures/adiabatic_eos.png (--quick:
output/study_eos_quick.png).
"""
import concurrent.futures
import json
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from hpm_petsc.studies.eos import loglog_slope, probe_run, ramp_options  # noqa: E402
from hpm_petsc.studies.runs import (  # noqa: E402
    save_figure, singleton_env, study_arguments)

ENV = singleton_env()
SERIES = {  # case, Q0·∫s dt (θ of the probe 0.5 → 2.8), Δt
    "exner": dict(case="cases/column_probe_heating.yaml", Q_int=23.5, dt=0.01),
    "theta": dict(case="cases/column_probe_theta_heating.yaml", Q_int=2.3, dt=0.005)}
AFTER = 50.0
RECORD = 0.05  # probes recorded every 0.05 time units
SETS = {"full": dict(T=(100.0, 200.0, 400.0, 800.0, 1600.0, 3200.0), profiles=("sin2", "bump"),
                     halved_up_to=800.0, amplitudes=(0.01, 0.03), amplitude_T=400.0),
        "quick": dict(T=(50.0, 100.0, 200.0), profiles=("sin2",), halved_up_to=50.0,
                      amplitudes=(), amplitude_T=None)}
AMPLITUDE = 0.06  # the cases' probe dz


def key(s):
    a = s.get("dz", AMPLITUDE)
    return (f"{s['series']}_{s['profile']}_T{s['T']:g}_dt{s['dt']:g}"
            + ("" if a == AMPLITUDE else f"_dz{a:g}"))


def options(s):
    return ramp_options(s["profile"], s["T"], s["dt"], SERIES[s["series"]]["Q_int"], AFTER,
                        RECORD, 200) + (
        ["-probes", f"[{{z: 1.0, dz: {s['dz']:g}}}]"] if "dz" in s else [])


def run_one(s, outroot, reuse):
    r = probe_run([sys.executable, "-m", "hpm_petsc", ROOT / SERIES[s["series"]]["case"],
                   "-output_plots", "false", "-output_progress", "false"],
                  outroot / key(s), options(s), reuse, s["T"], ENV, ROOT)
    return s, r


def invariant(series):
    """The series' adiabatic invariant in probe_response's names: I_pi (exner) or I (theta)."""
    return "I_pi" if series == "exner" else "I"


def specs_of(cfg):
    specs = []
    for series, sc in SERIES.items():
        for p in cfg["profiles"]:
            for T in cfg["T"]:
                specs.append(dict(series=series, profile=p, T=T, dt=sc["dt"]))
                if T <= cfg["halved_up_to"]:
                    specs.append(dict(series=series, profile=p, T=T, dt=sc["dt"] / 2))
        specs += [dict(series=series, profile=cfg["profiles"][0], T=cfg["amplitude_T"],
                       dt=sc["dt"], dz=a) for a in cfg["amplitudes"]]
    return sorted(specs, key=lambda s: -s["T"] / s["dt"])  # the longest runs first


def main(argv=None):
    args = study_arguments(__doc__, argv)
    cfg = SETS["quick" if args.quick else "full"]
    suffix = "_quick" if args.quick else ""
    outroot = ROOT / "output" / f"study_eos{suffix}"
    outroot.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = []
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        for s, r in pool.map(lambda s: run_one(s, outroot, args.reuse), specs_of(cfg)):
            rows.append(dict(s, **r))
            inv = invariant(s["series"])
            print(f"  {key(s):32s} J net {r['J_net']:+.2e}  {inv} max dev "
                  f"{r[inv + '_max_dev']:.3e}  net {r[inv + '_net']:+.2e} ({r['seconds']:.0f} s)",
                  flush=True)
    rows.sort(key=lambda r: (r["series"], r.get("dz", AMPLITUDE), r["profile"], r["dt"], r["T"]))
    result = dict(series=SERIES, rows=rows, fits={}, extrapolated={})
    for series, sc in SERIES.items():
        inv = invariant(series)
        for p in cfg["profiles"]:
            sel = [r for r in rows if r["series"] == series and r["profile"] == p
                   and r["dt"] == sc["dt"] and "dz" not in r]
            T = [r["T"] for r in sel]
            long = [k for k, r in enumerate(sel) if r["T"] >= 400.0] or list(range(len(sel)))
            fit = {}
            for name in (inv + "_max_dev", "J_osc_max", "J_max_dev", "J_pi_max_dev"):
                y = [r[name] for r in sel]
                fit[name] = loglog_slope(T, y)
                fit[name + "_long"] = loglog_slope([T[k] for k in long], [y[k] for k in long])
            result["fits"][f"{series}_{p}"] = fit
            ext = []
            for r in sel:
                half = [h for h in rows if h["series"] == series and h["profile"] == p
                        and h["T"] == r["T"] and h["dt"] == sc["dt"] / 2 and "dz" not in h]
                if half:
                    h = half[0]
                    ext.append(dict(T=r["T"], net=r[inv + "_net"], net_half=h[inv + "_net"],
                                    net_extrapolated=(4 * h[inv + "_net"] - r[inv + "_net"]) / 3,
                                    J_net=r["J_net"], J_net_half=h["J_net"],
                                    max_dev_dt_error=abs(r[inv + "_max_dev"]
                                                         - h[inv + "_max_dev"])
                                    / h[inv + "_max_dev"]))
            result["extrapolated"][f"{series}_{p}"] = ext
    result["wall_time_s"] = time.perf_counter() - t0
    report(result)
    out_json = ROOT / "output" / f"study_eos{suffix}.json"
    out_json.write_text(json.dumps(result, indent=1))
    fig = (ROOT / "output" / "study_eos_quick.png" if args.quick
           else ROOT / "docs" / "figures" / "adiabatic_eos.png")
    figure(result, cfg, outroot, fig)
    print(f"wrote {out_json.relative_to(ROOT)} and {fig.relative_to(ROOT)} "
          f"({result['wall_time_s']:.0f} s)")
    return result


def report(result):
    print(f"\n{'series':6s} {'profile':7s} {'dz':>5s} {'T':>6s} {'dt':>7s} {'Δω/ω':>8s} "
          f"{'ΔE_os/E':>8s} {'J net':>9s} {'π* ratio':>9s} {'J maxdev':>9s} {'J osc':>9s} "
          f"{'inv':>4s} {'maxdev':>9s} {'net':>9s} {'limit':>7s}")
    for r in result["rows"]:
        inv = invariant(r["series"])
        print(f"{r['series']:6s} {r['profile']:7s} {r.get('dz', AMPLITUDE):5.3f} {r['T']:6.0f} "
              f"{r['dt']:7.4f} {r['omega_change']:+8.4f} {r['E_os_change']:+8.4f} "
              f"{r['J_net']:+9.5f} {r['J_net_predicted']:+9.5f} {r['J_max_dev']:9.3e} "
              f"{r['J_osc_max']:9.3e} {inv:>4s} {r[inv + '_max_dev']:9.3e} "
              f"{r[inv + '_net']:+9.2e} {0.1 * abs(r['E_os_change']):7.4f}")
    print("\nslopes of ln(max dev) against ln T (all T; T ≥ 400):")
    for k, f in result["fits"].items():
        print(f"  {k:12s} " + "  ".join(
            f"{n} {f[n]['slope']:+.3f} (R² {f[n]['r2']:.3f}; {f[n + '_long']['slope']:+.3f})"
            for n in f if not n.endswith("_long")))
    print("\nnet change of the invariant after the ramp, Δt and Δt/2, extrapolated to Δt → 0:")
    for k, ext in result["extrapolated"].items():
        for e in ext:
            print(f"  {k:12s} T {e['T']:6.0f}  {e['net']:+.3e}  {e['net_half']:+.3e}  → "
                  f"{e['net_extrapolated']:+.3e}   (max dev Δt error {e['max_dev_dt_error']:.1e})")


def figure(result, cfg, outroot, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from hpm_petsc.io.diagnostics import read_diagnostics
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.4))
    p0 = cfg["profiles"][0]
    T0 = cfg["T"][1]
    for series, sc in SERIES.items():
        d = read_diagnostics(outroot / key(dict(series=series, profile=p0, T=T0, dt=sc["dt"]))
                             / "diagnostics.h5")
        t = np.asarray(d["probes/time"])
        J = d["probes/E_os_over_omega"][:, 0]
        rate = "Q/π*" if series == "exner" else "Q"
        ax[0].plot(t / T0, J / J[0], lw=0.7, label=f"E_os/ω, dθ/dt = {rate}")
        inv = d["probes/action"][:, 0] / (d["probes/pi_eq"][:, 0] if series == "exner" else 1.0)
        ax[0].plot(t / T0, inv / inv[0], lw=0.7, ls="--",
                   label=("I/π*, dθ/dt = Q/π*" if series == "exner" else "I, dθ/dt = Q"))
        if series == "exner":
            ax[0].plot(t / T0, d["probes/E_os"][:, 0] / d["probes/E_os"][0, 0], "k", lw=0.7,
                       label="E_os")
    ax[0].set_xlabel("t / T")
    ax[0].set_ylabel("relative to t = 0")
    ax[0].set_title(f"{p0} ramp, T = {T0:g}: heating on over [0, T]")
    ax[0].legend(fontsize=7)
    marks = {"sin2": "o", "bump": "s"}
    for series, sc in SERIES.items():
        inv = invariant(series)
        for p in cfg["profiles"]:
            sel = [r for r in result["rows"] if r["series"] == series and r["profile"] == p
                   and r["dt"] == sc["dt"] and "dz" not in r]
            T = [r["T"] for r in sel]
            ax[1].loglog(T, [r[inv + "_max_dev"] for r in sel], marks[p] + "-",
                         label=f"max dev {inv}, {series}, {p}")
            if series == "theta":
                ax[1].loglog(T, [r["J_osc_max"] for r in sel], marks[p] + ":",
                             label=f"E_os/ω oscillation, theta, {p}")
                ax[1].loglog(T, [r["J_max_dev"] for r in sel], marks[p] + "--", lw=0.8,
                             label=f"max dev E_os/ω, theta, {p}")
            ext = result["extrapolated"][f"{series}_{p}"]
            if ext:
                ax[2].loglog([e["T"] for e in ext], [abs(e["net_extrapolated"]) for e in ext],
                             marks[p] + "-", label=f"|net {inv}| (Δt → 0), {series}, {p}")
                ax[2].loglog([e["T"] for e in ext], [abs(e["net"]) for e in ext],
                             marks[p] + ":", lw=0.7, label=f"|net {inv}| at Δt = {sc['dt']:g}")
    T = np.array(cfg["T"])
    r0 = min((r for r in result["rows"] if r["series"] == "theta" and r["profile"] == p0
              and "dz" not in r and r["dt"] == SERIES["theta"]["dt"]), key=lambda r: r["T"])
    ax[1].loglog(T, r0["I_max_dev"] * T[0] / T, "k:", label="∝ 1/T")
    ax[1].axhline(0.1 * abs(r0["E_os_change"]), color="r", lw=0.8, label="1/10 of |ΔE_os|/E_os")
    ax[1].set_xlabel("ramp length T")
    ax[1].set_title("during the ramp")
    ax[1].legend(fontsize=6)
    ax[2].set_xlabel("ramp length T")
    ax[2].set_title("net change after the ramp")
    ax[2].legend(fontsize=6)
    save_figure(fig, path)


if __name__ == "__main__":
    main()
