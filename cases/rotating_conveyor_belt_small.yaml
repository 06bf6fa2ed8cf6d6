# rotating_conveyor_belt.yaml on 8×8×16 cells, 2×2×2 particles per cell (tests).
problem: conveyor_belt
grid:
  lower: [0.0, 0.0, 0.0]
  upper: [6.283185307179586, 6.283185307179586, 6.283185307179586]
  cells: [8, 8, 16]
  periodic: [true, true, false]
  order: 3
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
rotation: {f0: 1.0}
column: {pi_offset: 10.0, z_min: 0.25, z_start: 0.5, spacing: 0.5, per_cell: 2, z_end: 5.8904}
smoothing: {alpha: 0.7854, levels: 1, rtol: 1.0e-10}
heating:
  Q0: 1.0
  sigma: 0.8
  heat_centre: [4.71238898038469, 3.141592653589793, 3.141592653589793]
  cool_centre: [1.5707963267948966, 3.141592653589793, 3.141592653589793]
  period: 30.0
  profile: sin2
time: {dt: 0.02, steps: 1500}
output: {every: 10, plots: false, progress: false}
