# Cotter & Reich, "Adiabatic invariance and applications", §2.5 / Fig. 2.1:
# two fast oscillators with crossing frequencies
#   y_i'' = -omega_i(t)^2/eps^2 y_i -/+ e^{-t^2/2} [(y2-y1) + (y2-y1)^3],
#   omega_i(t)^2 = 1 + (-1)^i (0.5 - tanh t^2),
# y1 = y2 = 0, y1' = y2' = 1 at t0 = -10, stopped at t1 = 10.
# Output: |E(t1)-E(t0)|, |J(t1)-J(t0)|, |J1(t1)-J1(t0)| versus eps, and the fit
# log|dJ| = log C - c/eps.  Every value carries an error estimate (dt versus dt/2).
# Any leaf can be overridden on the command line, e.g. -physics_eps_count 50 -integrator_name rk4
problem: two_oscillators
physics:
  eps_min: 0.04          # eps interval of the paper
  eps_max: 0.1
  eps_count: 25          # number of eps values
  eps_spacing: linear    # linear | log | inverse (uniform in 1/eps)
  eps_list: null         # explicit list of eps values (overrides the range), e.g. [0.04, 0.05]
time:
  t0: -10.0
  t1: 10.0
  steps_per_period: 200  # steps per fast period 2 pi eps / omega_max (the check run uses 2x)
  dt: null               # fixed dt for every eps instead of steps_per_period
integrator:
  name: yoshida6         # verlet | yoshida4 | yoshida6 | rk4 | gbs (adaptive extrapolation)
  rtol: 1.0e-14          # gbs only
  atol: 1.0e-16          # gbs only
  columns: 8             # gbs only: extrapolation columns (order 2*columns)
output:
  dir: output/two_oscillators
  plot: true
