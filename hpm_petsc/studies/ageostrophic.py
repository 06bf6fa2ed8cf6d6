"""E_ag across a slow heating (§3.2.3, issue 8): the measurements of
scripts/study_ageostrophic.py, from a run's diagnostics.h5 series.

A balanced state is heated and cooled with Q0·s(t), s switched on and off over [0, T]; after
T the state is left alone.  Adiabatic theory (Benettin–Galgani–Giorgilli; §2.5's J) predicts
that what is left of the fast motion — the ageostrophic energy after the heating, not its
size during it — is exponentially small in ωT (ω the slowest fast frequency excited) for a
C∞ activation, and algebraically small for an activation with a jump in a derivative.

    ΔE_ag = [mean_{t > T} E_ag(t) − E_ag(0)] / max_t E_ag(t)
"""
import numpy as np


def slowest_period(f, n_min):
    """2π/min(|f|, N_min): the longest period of the inertia–gravity waves (ω between f and
    N, ω² = (N²k² + f²m²)/(k² + m²))."""
    return 2.0 * np.pi / min(abs(f), n_min)


def post_window(t, T, f, periods, n_min=np.inf):
    """Records after the heating: T < t ≤ T + periods·2π/min(|f|, N_min)."""
    t = np.asarray(t)
    return (t > T) & (t <= T + periods * slowest_period(f, n_min) + 1e-9)


def heating_response(series, T, f, periods=3.0, n_min=np.inf):
    """ΔE_ag of one run and what it is made of.  series: name → array (diagnostics.h5);
    the window after the heating is `periods` of the slowest inertia–gravity wave."""
    t = np.asarray(series["time"])
    e = np.asarray(series["ageostrophic_energy"])
    post = post_window(t, T, f, periods, n_min)
    if post.sum() < 8:
        raise ValueError("the run ends before the post-heating window")
    span = t[post][-1] - t[post][0]
    e_post = float(np.mean(e[post]))
    e_max = float(np.max(e))
    return dict(E_ag_initial=float(e[0]), E_ag_max=e_max, E_ag_post=e_post,
                E_ag_post_periods=float(span * abs(f) / (2.0 * np.pi)),
                delta_rel=(e_post - float(e[0])) / e_max if e_max > 0 else float("nan"),
                omega=dominant_frequency(t[post], [np.asarray(series[k])[post] for k in
                                                   ("ag_mode_u_cos", "ag_mode_u_sin",
                                                    "ag_mode_v_cos", "ag_mode_v_sin")]))


def dominant_frequency(t, signals, pad=64):
    """Angular frequency of the largest peak of Σ_j |FFT(hann · (s_j − mean s_j))|², zero-padded
    `pad`× and refined by a parabola through the peak's three bins (log power)."""
    t = np.asarray(t)
    n = len(t)
    dt = (t[-1] - t[0]) / (n - 1)
    w = np.hanning(n)
    m = pad * n
    power = np.zeros(m // 2 + 1)
    for s in signals:
        s = np.asarray(s, float)
        power += np.abs(np.fft.rfft(w * (s - s.mean()), m)) ** 2
    power[0] = 0.0
    i = int(np.argmax(power))
    if 0 < i < len(power) - 1 and np.all(power[i - 1:i + 2] > 0):
        a, b, c = np.log(power[i - 1:i + 2])
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den != 0 else 0.0
    else:
        shift = 0.0
    return float(2.0 * np.pi * (i + shift) / (m * dt))


def log_fit(x, y):
    """Least squares ln y = a + b x: dict(slope=b, intercept=a, r2) over the finite, positive y."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y) & (y > 0)
    x, ly = x[ok], np.log(y[ok])
    if len(x) < 2:
        return dict(slope=float("nan"), intercept=float("nan"), r2=float("nan"), n=int(len(x)))
    b, a = np.polyfit(x, ly, 1)
    res = ly - (a + b * x)
    tot = ly - ly.mean()
    r2 = 1.0 - float(res @ res) / float(tot @ tot) if tot @ tot > 0 else float("nan")
    return dict(slope=float(b), intercept=float(a), r2=r2, n=int(len(x)))


def buoyancy_frequency_column(z, g=1.0):
    """N(z) of the column family π⁰ = a + (1 + ε c(x))/z², θ = −g/∂_zπ⁰ ∝ z³: N² = 3g/z,
    whatever ε c(x) (scenes/geostrophic_balance.py, scenes/beta_plane.py)."""
    return np.sqrt(3.0 * g / np.asarray(z, float))


def inertia_gravity_frequency(N, f, k, m):
    """ω² = (N²k² + f²m²)/(k² + m²) (Boussinesq, hydrostatic or not)."""
    return np.sqrt((N * N * k * k + f * f * m * m) / (k * k + m * m))
