# geostrophic_balance.yaml on a 16×16 slice with 2×2 particles per cell (tests).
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
smoothing: {alpha: 0.7854, levels: 2, rtol: 1.0e-10}
time: {dt: 0.01, steps: 3000}
output: {every: 50, plots: false, progress: false}
