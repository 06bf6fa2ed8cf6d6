# Cotter & Reich §2.2, eqs (2.4)-(2.8): slow-fast system
#   x'' = -y^2/(2 eps^2) K'(x) - V_x(x,y),   y'' = -K(x) y / eps^2 - V_y(x,y)
# with the adiabatic invariant J (2.6), the reduced energy E_red (2.7) and the reduced
# Rubin–Ungar equation (2.8)  x'' = -V_x(x,0) - (J(0)/2) (sqrt K)'(x), integrated from
# the same x(0), x'(0), J(0).  Sweep over eps of max_t |x - x_red| and max_t |E_red - E_red(0)|.
problem: slow_fast
physics:
  eps_min: 0.003
  eps_max: 0.1
  eps_count: 13
  eps_spacing: log
  eps_list: null
  k: quadratic           # K(x): quadratic 1+k_a x^2 | exp exp(k_a x) | cosh cosh(k_a x)
  k_a: 1.0
  v_k: 1.0               # V(x,y) = v_k x^2/2 + v_q x^4/4 + v_g x y
  v_q: 0.0
  v_g: 0.0
  x0: 1.0
  v0: 0.0                # x'(0)
  j0: 1.0                # J(0), the same for every eps
  phase: 0.0             # fast angle at t0: y(0) = eps sqrt(j0/sqrt K) sin(phase), y'(0) = sqrt(j0 sqrt K) cos(phase)
time:
  t0: 0.0
  t1: 1.0
  steps_per_period: 64   # per fast period 2 pi eps / max sqrt(K) over the reachable x
  dt: null
integrator:
  name: yoshida6
  rtol: 1.0e-14
  atol: 1.0e-16
  columns: 8
output:
  dir: output/slow_fast
  plot: true
