# The adiabatic-invariance experiment of issue 8 (docs/adiabatic_balance.md): the balanced
# 2.5D slice of geostrophic_balance.yaml on 16×16 cells (tests), 4 particles per cell, heated and
# cooled at mid-height and switched on and off over T = 20 with the C∞ bump, then left alone
# for 3 periods of the slowest inertia–gravity wave, 2π/min(f, N_top), N_top = √(3g/5.89) =
# 0.714 (steps = (T + 26.4)/Δt).  E_ag after the heating against E_ag's
# maximum measures how well balance survives a slow process; scripts/study_ageostrophic.py
# sweeps f, α, the activation, Δt and the particles per cell.
problem: geostrophic_balance
grid:
  lower: [0.0, 0.0]
  upper: [6.283185307179586, 6.283185307179586]
  cells: [16, 16]
  periodic: [true, false]
  order: 3
  velocity_components: 3
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
rotation: {f0: 2.0}
column: {pi_offset: 10.0, z_min: 0.25, z_start: 0.5, spacing: 0.5, per_cell: 2, z_end: 5.8904}
geostrophic: {amplitude: 0.05, kx: 1, u0: 0.0}
smoothing: {alpha: 0.7854, levels: 2, rtol: 1.0e-10, solver: fft}
heating: {Q0: 0.5, sigma: 0.5, period: 20.0, profile: bump}
time: {dt: 0.01, steps: 4641}
output: {every: 5, plots: false, progress: false}
