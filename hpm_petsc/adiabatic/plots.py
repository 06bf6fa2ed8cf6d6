"""Matplotlib (Agg) figures for the §2 experiments."""
import numpy as np


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_two_oscillators(sw, fit, path, series=None):
    """Fig. 2.1: |E(t1)-E(t0)|, |J(t1)-J(t0)|, |J1(t1)-J1(t0)| versus eps (+ fit)."""
    plt = _plt()
    ncol = 2 if series else 1
    fig, axes = plt.subplots(1, ncol, figsize=(6.0 * ncol, 4.5), squeeze=False)
    ax = axes[0, 0]
    eps = sw["eps"]
    ax.semilogy(eps, np.abs(sw["dE"]), "s-", ms=3, label=r"$|E(t_1)-E(t_0)|$")
    ax.semilogy(eps, np.abs(sw["dJ"]), "o-", ms=3, label=r"$|J(t_1)-J(t_0)|$")
    ax.semilogy(eps, np.abs(sw["dJ1"]), "^-", ms=3, label=r"$|J_1(t_1)-J_1(t_0)|$")
    ax.semilogy(eps, sw["err_dJ"], ":", color="gray", label=r"error estimate of $|\Delta J|$")
    if fit is not None:
        e = np.linspace(eps.min(), eps.max(), 200)
        ax.semilogy(e, fit["C"] * np.exp(-fit["c"] / e), "k--",
                    label=rf"fit $C e^{{-c/\varepsilon}}$, c={fit['c']:.3f}, $R^2$={fit['r2']:.2f}")
    ax.set_xlabel(r"$\varepsilon$")
    ax.set_title("two oscillators (§2.5)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    if series:
        ax = axes[0, 1]
        for lab, rec in series.items():
            ax.plot(rec[:, 0], rec[:, 2] - rec[0, 2], lw=0.8, label=f"J - J(t0), {lab}")
            ax.plot(rec[:, 0], rec[:, 3] - rec[0, 3], lw=0.8, label=f"J1 - J1(t0), {lab}")
        ax.set_xlabel("t")
        ax.set_xlim(-4, 4)
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_varying_oscillator(sw, slope, table, path):
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    ax = axes[0]
    ax.loglog(sw["eps"], sw["max_rel_dj"], "o-", ms=3,
              label=rf"$\max_t|J-J_0|/J_0$ (slope {slope['slope']:.3f})")
    ax.loglog(sw["eps"], sw["err_max_rel_dj"], ":", color="gray", label="error estimate")
    ax.set_xlabel(r"$\varepsilon$")
    ax.set_title(r"varying oscillator (§2.1), $t\in[t_0,t_1]$")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax = axes[1]
    if table is not None:
        ax.loglog(table["eps"], table["ref"], "k-o", ms=3, label="converged (yoshida6)")
        ax.loglog(table["eps"], table["sv_dt_eps"], "s--", ms=4, label=r"Verlet, $\Delta t = O(\varepsilon)$")
        ax.loglog(table["eps"], table["sv_dt_eps2"], "^--", ms=4, label=r"Verlet, $\Delta t = O(\varepsilon^2)$")
        ax.set_xlabel(r"$\varepsilon$")
        ax.set_ylabel(r"$\max_t|J-J_0|/J_0$")
        ax.legend(fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_slow_fast(sw, slopes, series, path):
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    ax = axes[0]
    ax.loglog(sw["eps"], sw["max_dist"], "o-", ms=3,
              label=rf"$\max_t|x-x_{{red}}|$ (slope {slopes['dist']:.2f})")
    ax.loglog(sw["eps"], sw["max_dered"], "s-", ms=3,
              label=rf"$\max_t|E_{{red}}-E_{{red}}(0)|$ (slope {slopes['dered']:.2f})")
    ax.loglog(sw["eps"], sw["max_dj"], "^-", ms=3,
              label=rf"$\max_t|J-J(0)|$ (slope {slopes['dj']:.2f})")
    ax.set_xlabel(r"$\varepsilon$")
    ax.set_title("slow-fast system (§2.2)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax = axes[1]
    if series is not None:
        for lab, rec in series.items():
            ax.plot(rec[:, 0], rec[:, 3], lw=0.8, label=rf"$x-x_{{red}}$, {lab}")
        ax.set_xlabel("t")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_work_precision(rows, path):
    """rows: list of dicts with eps, method, wall, err (see study.work_precision)."""
    plt = _plt()
    eps_list = sorted({r["eps"] for r in rows})
    methods = []
    for r in rows:
        if r["method"] not in methods:
            methods.append(r["method"])
    fig, axes = plt.subplots(1, len(eps_list), figsize=(5.0 * len(eps_list), 4.5), squeeze=False)
    marks = dict(verlet="o", yoshida4="s", yoshida6="^", rk4="v", gbs="D")
    for ax, eps in zip(axes[0], eps_list):
        for m in methods:
            rr = [r for r in rows if r["eps"] == eps and r["method"] == m]
            if not rr:
                continue
            rr = [r for r in rr if r["err"] > 0]      # exact agreement with the reference: not plottable
            w = np.array([r["wall"] for r in rr])
            e = np.array([r["err"] for r in rr])
            ax.loglog(w, e, marker=marks.get(m, "o"), ms=4, label=m)
        ref = [r for r in rows if r["eps"] == eps][0]["ref_dJ"]
        ax.axhline(0.1 * abs(ref), color="k", ls=":", lw=0.8, label=r"$|\Delta J|/10$")
        ax.set_title(rf"$\varepsilon$ = {eps:g}, $\Delta J$ = {ref:.3e}")
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel(r"error in $\Delta J$")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
