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

ω_orbit and the orbit's centre (with heating.rate: theta).  diagnostics/buoyancy.py also
records ω_orbit, the orbit's own frequency in the frozen field (2π over its period), the
field's curvature averaged over the orbit.  E_os/ω_orbit loses the grid's part of the floor
(where Z_eq sits in its cell) and keeps the finite-amplitude part.  The orbit lags behind the
accelerating equilibrium: in the frame of Z_eq it feels −Z̈_eq and oscillates about
Z_c = Z_eq − Z̈_eq/ω², and E_os about Z_eq carries the cross term ω²(Z − Z_eq)(Z_eq − Z_c), of
relative size 2|Z̈_eq|/(ω²a) ∝ 1/(aT²).  The energy about Z_c,

    E_c = E_os + Z̈_eq (Z − Z_eq) + Z̈_eq²/(2ω²),

removes it (Z̈_eq: the second derivative of the recorded Z_eq, a local quadratic fit over
± one period, the time scale the orbit averages the spline's cell-to-cell structure over).
E_c/ω_orbit keeps the first-order adiabatic oscillation (∝ 1/T) and what remains of the floor:
J_orbit_max_dev, J_orbit_over_I_max_dev and J_centred_max_dev.  lag_components measures the
lag itself: the part of E_os/ω_orbit at ω in phase with Z − Z_eq, which the cross term predicts
to be −2Z̈_eq a/(ω²A²), and what E_c/ω_orbit keeps of it (lag_* in probe_response).

What J_π keeps of the ramp: the first-order adiabatic oscillation (at 2ω, ∝ 1/T: J_pi_osc_max,
J_π minus its mean over one period), the lag of the orbit behind the moving equilibrium
(∝ 1/(aT²)) and an anharmonic offset of E_os/ω against the true action (∝ a², independent
of T); J_pi_max_dev holds all three.
"""
import numpy as np

from ..diagnostics.buoyancy import orbit_angles, orbit_integrals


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
    orbit = _orbit_measures(series, t, e, om, z, ramp, J, I, probe)
    orbit.update(_lag_measures(series, T, probe))
    return dict(**orbit,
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


def _centred_energy(t, e, om, zeq, dz):
    """Z̈_eq (a local quadratic over ± one period of the recorded Z_eq) and the energy about the
    orbit's lag-corrected centre, E_c = E_os + Z̈_eq (Z − Z_eq) + Z̈_eq²/(2ω²) (module
    docstring)."""
    zdd = smooth_second_derivative(t, zeq, 2.0 * np.pi / np.nanmedian(om))
    return zdd, e + zdd * dz + zdd ** 2 / (2.0 * om ** 2)


def _orbit_measures(series, t, e, om, zeq, ramp, J, I, probe):
    """Max deviations during the ramp of E_os/ω_orbit, of (E_os/ω_orbit)/I and of E_c/ω_orbit
    (E_c the energy about the orbit's lag-corrected centre; module docstring).  NaN for runs
    recorded before probes/omega_orbit existed (omega_orbit_failed = −1); omega_orbit_failed
    counts the records where ω_orbit itself is NaN (a failed turning point), NaN there too."""
    names = ("J_orbit_max_dev", "J_orbit_over_I_max_dev", "J_centred_max_dev",
             "J_centred_local_max_dev")
    if "probes/omega_orbit" not in series:
        return dict(dict.fromkeys(names, float("nan")), omega_orbit_failed=-1)
    oo = np.asarray(series["probes/omega_orbit"])[:, probe]
    failed = int(np.count_nonzero(~np.isfinite(oo)))  # turning points or quadrature failed
    _, ec = _centred_energy(t, e, om, zeq, np.asarray(series["probes/dz"])[:, probe])
    K, Kc, Jc = e / oo, ec / oo, ec / om

    def dev(x):
        return float(np.max(np.abs(x[ramp] / x[0] - 1.0)))
    return dict(zip(names, (dev(K), dev(K / I), dev(Kc), dev(Jc))), omega_orbit_failed=failed)


def _lag_measures(series, T, probe):
    """lag_components summed up, a the probe's start |δZ| (it starts at rest at Z_eq + a):
    the largest |in-phase part| predicted from the lag, measured about Z_eq and about Z_c, and
    the largest |measured/predicted − 1| about Z_eq where |predicted| ≥ 0.3 × its largest."""
    a = abs(float(np.asarray(series["probes/dz"])[0, probe]))
    c = lag_components(series, T, a, probe)
    p = np.abs(c["predicted"])
    big = p >= 0.3 * p.max()  # all False when p holds a NaN
    worst = np.max(np.abs(c["about_eq"][big] / c["predicted"][big] - 1.0)) if big.any() \
        else np.nan
    return dict(lag_predicted_max=float(p.max()),
                lag_about_eq_max=float(np.max(np.abs(c["about_eq"]))),
                lag_about_centre_max=float(np.max(np.abs(c["about_centre"]))),
                lag_eq_vs_predicted=float(worst))


PHASE_FRACTIONS = (0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875)


def lag_components(series, T, a, probe=0, half_window=4.0, fractions=PHASE_FRACTIONS):
    """What of the orbit's lag the measures keep: at t = f·T for f in fractions, the part of
    E_os/ω_orbit and of E_c/ω_orbit (relative to their start) that oscillates at ω in phase
    with δZ = Z − Z_eq, from a least-squares fit over ± half_window on 1, δZ/a, ξ̇/(aω),
    (δZ/a)² and ξ̇δZ/(a²ω), with ξ̇ = w − Ż_eq the velocity in the frame of the equilibrium
    (Ż_eq the derivative of the recorded Z_eq).  The lab-frame w would not do: it carries
    Ż_eq, which puts −Ż_eq/(aω) × the 2ω part into the in-phase column.  About Z_eq the
    cross term ω²δZ(Z_eq − Z_c) = −Z̈_eq δZ gives the in-phase part −Z̈_eq a/(ω_orbit J₀),
    J₀ = E_os/ω_orbit at the start (`predicted`, Z̈_eq as in _orbit_measures; ≈ −2Z̈_eq a/(ω²A²)
    × (E_os/ω_orbit)/J₀ with A the orbit's amplitude); about the centre Z_c it should be gone.
    A force that feels θ a time τ late (heating.splitting strang: τ = Δt/2; lagged: Δt) holds
    the orbit about Z_eq(t − τ), Ż_eq τ below Z_eq, and leaves τ × `per_lag` = −ω²Ż_eq τ
    a/(ω_orbit J₀) (≈ −2Ż_eq τ a/A² × the same ratio) about Z_c.
    Returns time, about_eq, about_centre, predicted and per_lag, one value per window (NaN
    without probes/omega_orbit or probes/w, for a ≤ 0, or where a window holds < 10 records)."""
    t = np.asarray(series["probes/time"])
    centres = np.array([f * T for f in fractions])
    nan = np.full(len(centres), np.nan)
    if "probes/omega_orbit" not in series or "probes/w" not in series or not a > 0.0:
        return dict(time=centres, about_eq=nan, about_centre=nan, predicted=nan, per_lag=nan)
    e = np.asarray(series["probes/E_os"])[:, probe]
    om = np.asarray(series["probes/omega"])[:, probe]
    oo = np.asarray(series["probes/omega_orbit"])[:, probe]
    dz = np.asarray(series["probes/dz"])[:, probe]
    zeq = np.asarray(series["probes/z"])[:, probe] - dz
    zdd, ec = _centred_energy(t, e, om, zeq, dz)
    zdot = np.gradient(zeq, t)
    xi = np.asarray(series["probes/w"])[:, probe] - zdot
    out = dict(time=centres)
    for name, q in (("about_eq", e / oo), ("about_centre", ec / oo)):
        k = q / q[0] - 1.0
        c = []
        for tc in centres:
            sel = np.abs(t - tc) < half_window
            if sel.sum() < 10:  # too few records in the window for five columns
                c.append(np.nan)
                continue
            s, d = xi[sel] / (a * om[sel]), dz[sel] / a
            A = np.vstack([np.ones_like(d), d, s, d * d, s * d]).T
            c.append(np.linalg.lstsq(A, k[sel], rcond=None)[0][1])
        out[name] = np.array(c)
    at = np.array([np.argmin(np.abs(t - tc)) for tc in centres])
    scale = a / (oo[at] * e[0] / oo[0])  # δ(E/ω_orbit)/its start per unit δE/δZ, × a
    out["predicted"] = -scale * zdd[at]
    out["per_lag"] = -scale * om[at] ** 2 * zdot[at]
    return out


def smooth_second_derivative(t, x, half_width):
    """d²x/dt² from a least-squares quadratic over ± half_width about each record (Savitzky–
    Golay on uniformly spaced t); the records closer than half_width to an end take a cubic's
    second derivative, fitted to the first (last) full window and evaluated at each of them."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    h = float(np.median(np.diff(t)))
    if np.max(np.abs(np.diff(t) - h)) > 1e-6 * h:
        raise ValueError("smooth_second_derivative: the records are not evenly spaced in t")
    m = max(int(round(half_width / h)), 2)
    if len(x) < 2 * m + 1:
        return np.gradient(np.gradient(x, t), t)
    j = np.arange(-m, m + 1, dtype=float)
    coef = np.linalg.pinv(np.vstack([np.ones_like(j), j, j * j]).T)[2] * 2.0 / h ** 2
    out = np.empty_like(x)
    out[m:-m] = np.convolve(x, coef[::-1], mode="valid")
    for sl, edge in ((slice(0, 2 * m + 1), slice(0, m)), (slice(-2 * m - 1, None), slice(-m, None))):
        c = np.polyfit(j, x[sl], 3)
        out[edge] = (6.0 * c[0] * j[edge] + 2.0 * c[1]) / h ** 2
    return out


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


def continuum_probe(T, a, q_int=2.3, pi_offset=10.0, z0=1.0, g=1.0, after=50.0, record=0.05,
                    h=0.005, nodes=16):
    """The probe of cases/column_probe_theta_heating.yaml without the grid: Z̈ = −θ(t)∂_Zπ⁰ − g
    in the column's π⁰ = pi_offset + 1/Z², θ(0) = −g/∂_Zπ⁰(z0), dθ/dt = Q0 sin²(πt/T) on [0, T]
    (Q0 = 2q_int/T), started at rest at Z_eq + a; classical RK4 at step h.  Returns the series
    probe_response and lag_components read (probes/time, E_os, omega, omega_orbit, action, pi_eq,
    z, dz, w) with
    Z_eq = (2θ/g)^(1/3), ω² = 3g/Z_eq, and the action and ω_orbit by diagnostics/buoyancy.py's
    orbit_integrals on the exact potential: the continuum limit of the study's runs."""
    import math
    q0 = 2.0 * q_int / T
    th0 = z0 ** 3 * g / 2.0

    def theta(t):
        s = min(t, T)
        return th0 + q0 * (0.5 * s - T / (4.0 * math.pi) * math.sin(2.0 * math.pi * s / T))

    def acc(t, z):
        return 2.0 * theta(t) / z ** 3 - g

    every = int(round(record / h))
    n_rec = int(round((T + after) / record)) + 1
    z, w = z0 + a, 0.0
    rec = np.empty((n_rec, 3))
    rec[0] = 0.0, z, w
    for i in range(1, n_rec):
        for j in range(every):
            t = (i - 1) * record + j * h  # from the record's time: no drift over 10⁶ steps
            k1z, k1w = w, acc(t, z)
            k2z, k2w = w + 0.5 * h * k1w, acc(t + 0.5 * h, z + 0.5 * h * k1z)
            k3z, k3w = w + 0.5 * h * k2w, acc(t + 0.5 * h, z + 0.5 * h * k2z)
            k4z, k4w = w + h * k3w, acc(t + h, z + h * k3z)
            z += h / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z)
            w += h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w)
        rec[i] = i * record, z, w
    t, Z, W = rec.T
    th = np.array([theta(x) for x in t])
    zeq = (2.0 * th / g) ** (1.0 / 3.0)
    om2 = 3.0 * g / zeq
    thdot = np.where(t <= T, q0 * np.sin(np.pi * np.minimum(t, T) / T) ** 2, 0.0)
    zdot = thdot / th * g / om2

    def V(x):
        return th[:, None] * (1.0 / x ** 2 - 1.0 / zeq[:, None] ** 2) + g * (x - zeq[:, None])

    E = 0.5 * (W - zdot) ** 2 + V(Z[:, None])[:, 0]
    amp = np.sqrt(2.0 * E / om2)
    ends = np.stack([zeq - amp, zeq + amp], axis=1)
    for _ in range(8):  # Newton on V = E at both turning points
        dv = -2.0 * th[:, None] / ends ** 3 + g
        ends -= (V(ends) - E[:, None]) / dv
    c, hw = ends.mean(axis=1), 0.5 * (ends[:, 1] - ends[:, 0])
    kin = 2.0 * (E[:, None] - V(c[:, None] + hw[:, None] * np.cos(orbit_angles(nodes))))
    action, omega_orbit = orbit_integrals(hw, kin, nodes)
    col = lambda x: np.asarray(x)[:, None]  # noqa: E731  (one probe)
    return {"probes/time": t, "probes/E_os": col(E), "probes/omega": col(np.sqrt(om2)),
            "probes/omega_orbit": col(omega_orbit), "probes/action": col(action),
            "probes/pi_eq": col(pi_offset + 1.0 / zeq ** 2), "probes/z": col(Z),
            "probes/dz": col(Z - zeq), "probes/w": col(W)}
