# The §3.2.4 column with every particle given a smooth initial vertical velocity
# w_k = A sin(π (Z_k − Z_bottom)/(Z_top − Z_bottom)): a standing oscillation about balance.
problem: hydrostatic_column
grid:
  lower: [0.25]
  upper: [3.25]
  cells: [64]
  periodic: [false]
  order: 3
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
column:
  pi_offset: 10.0
  z_start: 0.5
  spacing: 0.25
  z_end: 2.5
  balance_correction: true
perturbation:
  kind: velocity
  amplitude: 0.01
  mode: 1
probes:                # massless test particles displaced by 1e-4 (buoyancy frequency ≈ √(3g/z0))
  - {z: 1.0, dz: 1.0e-4}
  - {z: 2.0, dz: 1.0e-4}
  - {z: 3.0, dz: 1.0e-4}
time:
  dt: 0.01
  steps: 10000
output:
  every: 10
