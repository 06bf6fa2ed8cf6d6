# A warm, pressure-neutral bubble in the §3.2.4 slice (the docs/scenes.md example): θ up by 1%
# in a Gaussian of width 0.5 at (π, 2), masses down by the same factor; it rises.
problem: warm_bubble
grid:
  lower: [0.0, 0.0]
  upper: [6.283185307179586, 6.283185307179586]
  cells: [32, 32]
  periodic: [true, false]
  order: 3
column: {pi_offset: 10.0, z_min: 0.25, z_start: 0.5, spacing: 0.25, per_cell: 4, z_end: 6.0868}
bubble: {amplitude: 0.01, sigma: 0.5, centre: [3.141592653589793, 2.0]}
smoothing: {alpha: 0.3927, levels: 3, rtol: 1.0e-10}
time: {dt: 0.01, steps: 500}
output: {every: 10, field_times: [5.0]}
