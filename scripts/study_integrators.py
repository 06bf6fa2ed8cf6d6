"""Integrator × smoothing study for the conveyor belt (issue 3, acceptance 4).

For each configuration: (a) the conveyor belt with heating → residual E_kin(T)/max E_kin and
wall time; (b) heating off, smooth perturbation over the same time → energy error and drift.
Integrators are compared at equal cost per unit time (force evaluations per unit time).

    python scripts/study_integrators.py [--case cases/conveyor_belt_small.yaml] [--np 1]
Writes output/study_integrators.json and prints a Markdown table.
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

# name, integrator, splitting, alpha, dt, force evaluations per step (with heating)
CONFIGS = [
    ("SV (Strang), α=0.3927", "verlet", "strang", 0.3927, 0.01, 2),
    ("SV (lagged heating), α=0.3927", "verlet", "lagged", 0.3927, 0.01, 1),
    ("RK4, α=0.3927", "rk4", "strang", 0.3927, 0.025, 5),
    ("Heun, α=0.3927", "heun", "strang", 0.3927, 0.015, 3),
    ("SV (Strang), α=0", "verlet", "strang", 0.0, 0.01, 2),
    ("SV (Strang), α=0", "verlet", "strang", 0.0, 0.002, 2),
    ("RK4, α=0", "rk4", "strang", 0.0, 0.005, 5),
]


def run(case, out, opts, np_):
    cmd = [sys.executable, "-m", "hpm_petsc", str(case), "-output_dir", str(out),
           "-output_plots", "false", "-output_field_times", "[]", "-output_progress", "false"]
    cmd += [str(o) for o in opts]
    if np_ > 1:
        cmd = ["mpiexec", "-n", str(np_)] + cmd
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=ENV)
    wall = time.perf_counter() - t0
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() \
        else {}
    return res, wall, summary


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "cases" / "conveyor_belt_small.yaml"))
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--period", type=float, default=30.0)
    ap.add_argument("--out", default=str(ROOT / "output" / "study_integrators"))
    args = ap.parse_args()
    outroot = pathlib.Path(args.out)
    outroot.mkdir(parents=True, exist_ok=True)
    from hpm_petsc.io.diagnostics import read_diagnostics
    rows = []
    for k, (label, integ, split, alpha, dt, evals) in enumerate(CONFIGS):
        steps = int(round(args.period / dt))
        base = ["-integrator_name", integ, "-heating_splitting", split, "-smoothing_alpha",
                alpha, "-time_dt", dt, "-time_steps", steps, "-heating_period", args.period,
                "-output_every", max(int(round(0.1 / dt)), 1)]
        res, wall, s = run(args.case, outroot / f"c{k}_heat", base, args.np)
        row = dict(label=label, integrator=integ, splitting=split, alpha=alpha, dt=dt,
                   force_evals_per_time=evals / dt, status=s.get("status", "failed"),
                   wall_time_s=wall, time_per_step_s=s.get("time_per_step_s"))
        if s.get("status") == "ok":
            row["ekin_ratio"] = s["kinetic_energy_final"] / s["kinetic_energy_max"]
        else:
            row["message"] = res.stderr.strip().splitlines()[-1] if res.stderr.strip() else ""
        res, _, s2 = run(args.case, outroot / f"c{k}_energy",
                         base + ["-heating_Q0", 0, "-perturbation_kind", "velocity",
                                 "-perturbation_amplitude", 0.01, "-perturbation_kx", 1],
                         args.np)
        if s2.get("status") == "ok":
            d = read_diagnostics(outroot / f"c{k}_energy" / "diagnostics.h5")
            e = (d["total"] - d["total"][0]) / s2["energy_scale"]
            row["energy_err_max"] = float(np.abs(e).max())
            row["energy_drift"] = float(np.polyfit(d["time"], e, 1)[0] * d["time"][-1])
        else:
            row["energy_status"] = s2.get("status", "failed")
        rows.append(row)
        print(json.dumps(row), flush=True)
    (outroot.parent / "study_integrators.json").write_text(json.dumps(rows, indent=2))
    print("\n| configuration | Δt | force evals / unit time | E_kin(T)/max E_kin | "
          "max\\|ΔE\\|/E_pert (Q=0) | drift over T | wall time [s] |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        ratio = f"{r['ekin_ratio']:.3e}" if "ekin_ratio" in r else r["status"]
        err = f"{r['energy_err_max']:.2e}" if "energy_err_max" in r else r.get("energy_status")
        drift = f"{r['energy_drift']:+.2e}" if "energy_drift" in r else "—"
        print(f"| {r['label']} | {r['dt']} | {r['force_evals_per_time']:.0f} | {ratio} | {err} | "
              f"{drift} | {r['wall_time_s']:.1f} |")


if __name__ == "__main__":
    main()
