"""Figures of a finished run:  python -m hpm_petsc.plot OUTPUT_DIR

- kinetic_energy.png   E_kin(t) on a log scale (Fig. 3.2), with rotation also E_ag(t), and the
                       total-energy error
- circulation_tXX.png  velocity at grid points over θ′ at each saved time (Fig. 3.1), 2D runs;
                       3D runs: a horizontal cut at mid-height and a vertical cut at mid-y
"""
import pathlib
import sys

import numpy as np


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def energy_figure(outdir):
    from .io.diagnostics import read_diagnostics
    d = read_diagnostics(outdir / "diagnostics.h5")
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    curves = [("kinetic", "E_kin")]
    if "ageostrophic_energy" in d:
        curves.append(("ageostrophic_energy", "E_ag (ageostrophic)"))
    top = max([float(np.nanmax(d[k])) for k, _ in curves if d[k].size] + [0.0])
    for key, label in curves:
        y = d[key]
        if top > 0:
            a1.semilogy(d["time"], np.maximum(y, top * 1e-12), label=label)
        else:
            a1.plot(d["time"], y, label=label)
    if top > 0:
        a1.set_ylim(top * 1e-8, top * 3)
    if len(curves) > 1:
        a1.legend()
    a1.set_ylabel("energy")
    a1.set_title("kinetic energy (cf. Fig. 3.2)")
    a2.plot(d["time"], d["total"] - d["total"][0])
    a2.set_ylabel("E(t) − E(0)")
    a2.set_xlabel("t")
    return _save(fig, plt, outdir / "kinetic_energy.png")


def _axis(f, a):
    lo, hi, n = f["lower"][a], f["upper"][a], int(f["nodes"][a])
    return lo + (hi - lo) * np.arange(n) / (n if f["periodic"][a] else n - 1)


def _panel(fig, ax, a1, a2, theta_prime, q1, q2, stride, labels, title):
    """θ′ (colour, symmetric range ignoring the wall rows) with velocity arrows (q1, q2)."""
    inner = np.abs(theta_prime[2:-2]) if theta_prime.shape[0] > 8 else np.abs(theta_prime)
    vmax = float(np.percentile(inner, 99.5)) or 1.0
    pc = ax.pcolormesh(a1, a2, theta_prime, cmap="RdBu_r", vmin=-vmax, vmax=vmax,
                       shading="auto")
    fig.colorbar(pc, ax=ax, label="θ′")
    ax.quiver(a1[::stride], a2[::stride], q1[::stride, ::stride], q2[::stride, ::stride])
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_title(title)
    ax.set_aspect("equal")


def _save(fig, plt, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def circulation_figures(outdir, stride=None):
    """2D runs: Fig. 3.1 at each saved time; 3D runs: cut_figures."""
    from .io.fields import read_fields
    f = read_fields(outdir / "fields.h5")
    if len(f["nodes"]) == 3:
        return cut_figures(outdir, f)
    if len(f["nodes"]) != 2:
        return []
    nx, nz = (int(n) for n in f["nodes"])
    x, z = _axis(f, 0), _axis(f, 1)
    plt = _plt()
    stride = stride or max(nx // 32, 1)
    paths = []
    for k, t in enumerate(f["time"]):
        u, w, th = (f[c][k].reshape(nz, nx) for c in ("u", "w", "theta_prime"))
        fig, ax = plt.subplots(figsize=(7, 6))
        _panel(fig, ax, x, z, th, u, w, stride, ("x", "z"),
               f"velocity at grid points, t = {t:g} (cf. Fig. 3.1)")
        paths.append(_save(fig, plt, outdir / f"circulation_t{t:g}.png"))
    return paths


def cut_figures(outdir, f):
    """3D runs: θ′ with velocity arrows on the horizontal cut at mid-height (u, v) and on the
    vertical x–z cut at mid-y (u, w), for each saved time."""
    nx, ny, nz = (int(n) for n in f["nodes"])
    x, y, z = (_axis(f, a) for a in range(3))
    plt = _plt()
    stride = max(nx // 16, 1)
    paths = []
    for k, t in enumerate(f["time"]):
        th, u, v, w = (f[c][k].reshape(nz, ny, nx) for c in ("theta_prime", "u", "v", "w"))
        fig, (ah, av) = plt.subplots(1, 2, figsize=(12, 5.5))
        iz, iy = nz // 2, ny // 2
        _panel(fig, ah, x, y, th[iz], u[iz], v[iz], stride, ("x", "y"),
               f"t = {t:g}, cut at z = {z[iz]:.3g}")
        _panel(fig, av, x, z, th[:, iy, :], u[:, iy, :], w[:, iy, :], stride, ("x", "z"),
               f"t = {t:g}, cut at y = {y[iy]:.3g}")
        paths.append(_save(fig, plt, outdir / f"circulation_t{t:g}.png"))
    return paths


def make_plots(outdir):
    """The figures of a run (quietly: a blown-up run's NaN fields must not print warnings
    before its one-line message)."""
    import warnings
    outdir = pathlib.Path(outdir)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        paths = [energy_figure(outdir)]
        if (outdir / "fields.h5").exists():
            paths += circulation_figures(outdir)
    return paths


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or not (pathlib.Path(argv[0]) / "diagnostics.h5").exists():
        sys.stderr.write("usage: python -m hpm_petsc.plot OUTPUT_DIR (a run's output directory "
                         "with diagnostics.h5)\n")
        return 2
    for p in make_plots(argv[0]):
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
