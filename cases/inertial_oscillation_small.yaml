# inertial_oscillation.yaml on 6×6×16 cells (tests).
problem: inertial_oscillation
grid:
  lower: [0.0, 0.0, 0.0]
  upper: [6.283185307179586, 6.283185307179586, 6.283185307179586]
  cells: [6, 6, 16]
  periodic: [true, true, false]
  order: 3
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
rotation: {f0: 2.0}
column: {pi_offset: 10.0, z_min: 0.25, z_start: 0.5, spacing: 0.5, per_cell: 2, z_end: 5.8904}
inertial: {u0: 0.05, v0: 0.0}
smoothing: {alpha: 0.7854, levels: 1, rtol: 1.0e-10}
time: {dt: 0.02, steps: 3200}
output: {every: 5, plots: false, progress: false}
