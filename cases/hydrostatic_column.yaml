# The hydrostatic column of Cotter & Reich §3.2.4, at rest.
# Grid z_i = iΔz with Δz = 3/64 (the paper's 2D slice uses 2π/128 ≈ 0.049), π⁰_i = 10 + 1/z_i²,
# particles Z_k(0) = 1/2 + kΔz/4 up to the domain top, R = p0 = R/c_v = c_p = 1, g = 1.
problem: hydrostatic_column
grid:
  lower: [0.25]        # bottom wall (π⁰ is singular at z = 0)
  upper: [3.25]        # top wall; the grid reaches above the column so probes at z = 3 fit
  cells: [64]
  periodic: [false]
  order: 3             # cubic B-splines
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
column:
  pi_offset: 10.0
  z_start: 0.5
  spacing: 0.25        # Δz/4 between particles
  z_end: 2.5           # top of the particle column (acoustic CFL, docs/column.md)
  balance_correction: true
time:
  dt: 0.01
  steps: 10000
output:
  every: 10
