# The β-plane anomaly's Rossby drift (scripts/study_beta_drift.py, tests/test_beta_drift.py):
# beta_plane_small.yaml with a small anomaly (ε = 0.005: linear, |v| ≤ 1.3e-3 against phase
# speeds ≥ 0.016) of width σ = 1.2 (its spectrum is dominated by the first x-mode k = 1 and the
# first channel mode l = π/L_y = 1/2), run to T = 60.  The study refines the grid with
# α = 2Δz (-grid_cells, -smoothing_alpha, -smoothing_levels).
problem: beta_plane
grid:
  lower: [0.0, 0.0, 0.0]
  upper: [6.283185307179586, 6.283185307179586, 6.283185307179586]
  cells: [8, 8, 16]
  periodic: [true, false, false]
  order: 3
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
rotation: {f0: 2.0, beta: 0.1}
column: {pi_offset: 10.0, z_min: 0.25, z_start: 0.5, spacing: 0.5, per_cell: 2, z_end: 5.8904}
anomaly: {amplitude: 0.005, sigma: 1.2}
smoothing: {alpha: 0.7854, levels: 1, rtol: 1.0e-10}
time: {dt: 0.02, steps: 3000}
output: {every: 10, plots: false, progress: false}
