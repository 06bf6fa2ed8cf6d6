# A small conveyor belt (§3.2.4) for tests: 32×32 grid on [0, 2π]², 16 particles per cell.
problem: conveyor_belt
grid:
  lower: [0.0, 0.0]
  upper: [6.283185307179586, 6.283185307179586]
  cells: [32, 32]
  periodic: [true, false]
  order: 3
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
column: {pi_offset: 10.0, z_min: 0.25, z_start: 0.5, spacing: 0.25, per_cell: 4, z_end: 6.0868}
smoothing: {alpha: 0.3927, levels: 3, rtol: 1.0e-10}
heating: {Q0: 0.5, sigma: 0.5, period: 30.0, profile: sin2}
time: {dt: 0.01, steps: 200}
output: {every: 10, field_times: [1.0, 2.0]}
