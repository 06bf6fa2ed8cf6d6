"""E_os/ω under slow heating (§3.2.3, (3.17); issue 8): measurements of scripts/study_eos.py
from a run's probe series (diagnostics/buoyancy.py: E_os about the moving equilibrium, ω and
π*(Z_eq) per step).

A massless probe oscillating about its equilibrium Z_eq is heated, θ̇ = Q/π*(Z) (3.7), with
Q uniform in space; its θ grows, Z_eq rises (θ ∂_Zπ* = −g) and ω² = θ ∂²_Zπ*(Z_eq) changes.
E_os/ω would be the adiabatic invariant if θ̇ were the same all along the orbit.  It is not:
the parcel is heated more at the top of its orbit, where π* is smaller, and the orbit average
adds ⟨dE_os/dt⟩ = −θ̇ (π*′)² ⟨δZ²⟩/π* to the adiabatic change.  With θ̇ = −θπ*″Ż_eq/π*′ (from
the moving equilibrium) this is d ln(E_os/ω) = d ln π*(Z_eq): it is

    J_π = E_os / (ω π*(Z_eq))

that is invariant, to leading order in the amplitude, for any background; E_os/ω changes by
the factor π*(Z_eq,end)/π*(Z_eq,0) however slow the heating (−6.2 % for z: 1 → 1.76 in the
paper's π⁰ = 10 + 1/z²).

With dθ/dt = Q (heating.rate: theta) θ is a slow function of time along the orbit and the
action I itself (E_os/ω at small amplitude) is the invariant: probe_response also gives
I_max_dev, I_net and J_osc_max (E_os/ω minus its one-period mean).  J_over_I_max_dev and
J_over_I_net measure (E_os/ω)/I against its start.  I is computed from E_os in the frozen
field, so this is nearly a function of Z_eq and the orbit's energy alone, and E_os/ω's max
deviation tends to it, not to zero, as the ramp gets slower (scripts/study_eos_floor.py).

I_π = I/π*(Z_eq), with I the orbit's action (diagnostics/buoyancy.py), is the same invariant
without the small-amplitude form: E_os/ω takes ω at the equilibrium, the orbit sees the
field's curvature over ±a, and on the spline grid the two differ by an amount that depends on
where Z_eq sits in its cell.

What J_π keeps of the ramp: the first-order adiabatic oscillation (at 2ω, ∝ 1/T: J_pi_osc_max,
J_π minus its mean over one period), the lag of the orbit behind the moving equilibrium
(∝ 1/(aT²)) and an anharmonic offset of E_os/ω against the true action (∝ a², independent
of T); J_pi_max_dev holds all three.
"""
import numpy as np


def probe_response(series, T, probe=0):
    """Changes of E_os, ω, E_os/ω and J_π over a heating on [0, T] for one probe; the values
    'after' are means over the records after T.  series: diagnostics.h5's probes/* arrays."""
    t = np.asarray(series["probes/time"])
    e = np.asarray(series["probes/E_os"])[:, probe]
    om = np.asarray(series["probes/omega"])[:, probe]
    pe = np.asarray(series["probes/pi_eq"])[:, probe]
    z = np.asarray(series["probes/z"])[:, probe] - np.asarray(series["probes/dz"])[:, probe]
    J = e / om
    Jp = J / pe
    I = np.asarray(series["probes/action"])[:, probe] if "probes/action" in series \
        else np.full_like(Jp, np.nan)
    Ip = I / pe
    after = t > T
    if after.sum() < 16:
        raise ValueError("no records after the heating")
    ramp = t <= T
    osc = Jp - period_mean(t, Jp, om)
    iosc = Ip - period_mean(t, Ip, om)
    ji = (J / I) / (J[0] / I[0])
    return dict(
        omega_change=float(om[after].mean() / om[0] - 1.0),
        E_os_change=float(e[after].mean() / e[0] - 1.0),
        J_net=float(J[after].mean() / J[0] - 1.0),
        J_pi_net=float(Jp[after].mean() / Jp[0] - 1.0),
        J_net_predicted=float(pe[after].mean() / pe[0] - 1.0),
        J_max_dev=float(np.max(np.abs(J[ramp] / J[0] - 1.0))),
        J_pi_max_dev=float(np.max(np.abs(Jp[ramp] / Jp[0] - 1.0))),
        J_pi_after_spread=float(np.ptp(Jp[after]) / Jp[0]),
        J_pi_osc_max=float(np.max(np.abs(osc[ramp])) / Jp[0]),
        I_pi_max_dev=float(np.max(np.abs(Ip[ramp] / Ip[0] - 1.0))),
        I_pi_net=float(Ip[after].mean() / Ip[0] - 1.0),
        I_pi_osc_max=float(np.max(np.abs(iosc[ramp])) / Ip[0]),
        I_max_dev=float(np.max(np.abs(I[ramp] / I[0] - 1.0))),
        I_net=float(I[after].mean() / I[0] - 1.0),
        J_osc_max=float(np.max(np.abs((J - period_mean(t, J, om))[ramp])) / J[0]),
        J_over_I_max_dev=float(np.max(np.abs(ji[ramp] - 1.0))),
        J_over_I_net=float(ji[after].mean() - 1.0),
        z_eq_initial=float(z[0]), z_eq_final=float(z[after].mean()))


def ramp_options(profile, T, dt, q_int, after, record, fields):
    """The command-line options of one heating ramp of the probe cases (scripts/study_eos.py,
    study_eos_floor.py): Q0 = q_int/(T ∫s), the same heat for every T and profile; T + after
    time units at dt; about `fields` field outputs; probes recorded every `record` time units."""
    q0 = q_int / (T * profile_integral(profile))
    steps = int(round((T + after) / dt))
    return ["-heating_profile", profile, "-heating_period", f"{T:g}",
            "-heating_Q0", f"{q0:.17g}", "-time_dt", f"{dt:g}", "-time_steps", str(steps),
            "-output_every", str(max(steps // fields, 1)),
            "-output_probes_every", str(int(round(record / dt)))]


def probe_run(cmd, out, opts, reuse, T, env, cwd):
    """Run cmd + opts into out (studies.runs.cached_run: kept with reuse) and measure its probe
    with probe_response over the ramp [0, T].  Adds `seconds`, the run's own wall time (from its
    summary.json, so also for a run kept by --reuse), and `reused`.  A failed run exits the
    study with one line naming out."""
    import json
    from hpm_petsc.io.diagnostics import read_diagnostics
    from hpm_petsc.studies.runs import cached_run
    code, msg, seconds = cached_run(cmd, out, opts, reuse, env, cwd)
    if code != 0:
        raise SystemExit(f"{out.name} failed (exit {code}): {msg}")
    r = probe_response(read_diagnostics(out / "diagnostics.h5"), T)
    r.update(seconds=json.loads((out / "summary.json").read_text())["wall_time_s"],
             reused=seconds is None)
    return r


def period_mean(t, x, omega):
    """x averaged over one local oscillation period 2π/ω(t), centred (the slow part of x; the
    edges use what the record holds)."""
    t = np.asarray(t)
    c = np.concatenate([[0.0], np.cumsum(0.5 * (x[1:] + x[:-1]) * np.diff(t))])
    half = np.pi / np.asarray(omega)
    lo = np.clip(t - half, t[0], t[-1])
    hi = np.clip(t + half, t[0], t[-1])
    ci = np.interp(hi, t, c) - np.interp(lo, t, c)
    return ci / np.maximum(hi - lo, 1e-300)


def loglog_slope(x, y):
    """Least-squares slope of ln y against ln x, with R²."""
    lx, ly = np.log(np.asarray(x, float)), np.log(np.asarray(y, float))
    b, a = np.polyfit(lx, ly, 1)
    res = ly - (a + b * lx)
    tot = ly - ly.mean()
    return dict(slope=float(b), r2=float(1.0 - (res @ res) / (tot @ tot)) if tot @ tot > 0
                else float("nan"))


def profile_integral(profile):
    """∫₀¹ s(τ) dτ of the activation (heating.py): sin² → 1/2, the bump → 0.6035."""
    u = np.linspace(-1.0, 1.0, 200001)[1:-1]
    if profile == "sin2":
        return 0.5
    return float(np.trapz(np.exp(1.0 - 1.0 / (1.0 - u * u)), u) / 2.0)
