# Cotter & Reich §2.1, eq. (2.1): slowly varying harmonic oscillator
#   y'' = -eps^-2 omega(t)^2 y,   J = (y'^2 + eps^-2 omega^2 y^2) / omega.
# Sweep over eps of max_{t in [t0,t1]} |J(t)-J(t0)|/J(t0)  (expected O(eps)), and the
# step-size remark: Störmer–Verlet with dt = O(eps) versus dt = O(eps^2).
problem: varying_oscillator
physics:
  eps_min: 0.001
  eps_max: 0.1
  eps_count: 25
  eps_spacing: log       # linear | log | inverse
  eps_list: null
  omega: sin             # sin: 1+a sin(b t) | tanh: 1+a tanh(b t) | linear: 1+a t | gauss: 1+a exp(-b t^2)
  omega_a: 0.5
  omega_b: 1.0
  y0: 0.0                # y(t0)
  v0: 1.0                # y'(t0); J(t0) = v0^2/omega(t0) is then independent of eps
time:
  t0: 0.0
  t1: 1.0
  steps_per_period: 64   # per fast period 2 pi eps / max omega
  dt: null
integrator:
  name: yoshida6
  rtol: 1.0e-14
  atol: 1.0e-16
  columns: 8
verlet:                  # Störmer–Verlet step-size table (§2.1 remark)
  enabled: true
  dt_eps: 0.2            # dt = dt_eps * eps    (linear stability limit only)
  dt_eps2: 2.0           # dt = dt_eps2 * eps^2 (condition (2.3))
  eps_list: [0.1, 0.03, 0.01, 0.003, 0.001]
output:
  dir: output/varying_oscillator
  plot: true
