"""The rotating scenes at the sizes of issue 7 (a benchmark: prints a table, writes JSON).

    python scripts/bench_rotating.py [--np 2] [--skip-scale]

1. cases/rotating_conveyor_belt.yaml (3D, 32×32×36 cells, 262 144 particles, f0 = 1) at
   T = 30 and T = 60 (the adiabatic return E_ag(T)/max E_ag, and E_kin(T)/max E_kin), and
   with f0 = 0 (E_kin(T)/max E_kin as in 2D); wall time and ms/step by stage;
2. scale: the same belt on 64×64×72 cells with 2×2×2 particles per cell (2 097 152
   particles) for 100 steps: ms/step and peak memory per rank.
Writes output/bench_rotating.json.
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "rotating_conveyor_belt.yaml"
RUNS = {
    "f1_T30": [],
    "f1_T60": ["-heating_period", "60", "-time_steps", "3000"],
    "f0_T30": ["-rotation_f0", "0"],
}
SCALE = ["-grid_cells", "[64, 64, 72]", "-column_z_end", "6.107", "-time_steps", "100",
         "-output_field_times", "[]", "-output_plots", "false"]


def run(name, extra, np_, reuse=False):
    out = ROOT / "output" / "bench_rotating" / name
    if reuse and (out / "summary.json").exists():
        return summarize(json.loads((out / "summary.json").read_text()))
    cmd = ["mpiexec", "-n", str(np_), sys.executable, "-m", "hpm_petsc", str(CASE),
           "-output_dir", str(out), "-output_progress", "false", *extra]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1", OMP_NUM_THREADS="1",
               NUMBA_NUM_THREADS="1")
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=str(ROOT))
    if res.returncode != 0:
        raise SystemExit(f"{name} failed: {res.stderr.strip()}")
    return summarize(json.loads((out / "summary.json").read_text()))


def summarize(s):
    steps = max(s["steps"], 1)
    return dict(particles=s["particles"], steps=s["steps"], wall_time_s=s["wall_time_s"],
                ms_per_step=1e3 * s["time_per_step_s"],
                ms_per_step_by_stage={k: round(1e3 * v / steps, 3)
                                      for k, v in s["stage_times_s"].items()},
                kinetic_return=s.get("kinetic_return"),
                ageostrophic_energy_return=s.get("ageostrophic_energy_return"),
                ageostrophic_energy_max=s.get("ageostrophic_energy_max"),
                kinetic_energy_max=s["kinetic_energy_max"],
                energy_rel_error_max=s["energy_rel_error_max"],
                mass_conserved=s["mass_final"] == s["mass_initial"],
                peak_memory_mb_per_rank=s["peak_memory_mb_per_rank"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--skip-scale", action="store_true")
    ap.add_argument("--reuse", action="store_true", help="read runs whose summary.json exists")
    args = ap.parse_args()
    results = {name: run(name, extra, args.np, args.reuse) for name, extra in RUNS.items()}
    if not args.skip_scale:
        results["scale_2M"] = run("scale_2M", SCALE, args.np, args.reuse)
    r = results
    print(f"{'run':10s} {'particles':>10s} {'steps':>6s} {'wall s':>8s} {'ms/step':>8s} "
          f"{'E_kin ret':>10s} {'E_ag ret':>10s} {'peak MB/rank':>14s}")
    for name, v in r.items():
        eag = v["ageostrophic_energy_return"]
        print(f"{name:10s} {v['particles']:10d} {v['steps']:6d} {v['wall_time_s']:8.1f} "
              f"{v['ms_per_step']:8.2f} {v['kinetic_return'] or 0:10.3e} "
              f"{eag if eag is not None else float('nan'):10.3e} "
              f"{max(v['peak_memory_mb_per_rank']):14.0f}")
    ratio = r["f1_T30"]["ageostrophic_energy_return"] / r["f1_T60"]["ageostrophic_energy_return"]
    print(f"E_ag(T)/max E_ag falls {ratio:.1f}x from T = 30 to T = 60")
    results["ageostrophic_return_ratio_T30_over_T60"] = ratio
    out = ROOT / "output" / "bench_rotating.json"
    out.write_text(json.dumps(results, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
