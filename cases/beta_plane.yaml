# A balanced anomaly on the β-plane: 3D channel [0, 2π]³, periodic x, walls in y and z,
# f = 2 + 0.1 (y − π).  π⁰ = 10 + (1 + ε G(x, y))/z², G a Gaussian of width 0.8 at the
# centre; θ from (3.15), (u, v) = (u_g, v_g) with the local f.  The split Coriolis drift of
# stepping/rotation.py (K-symplectic, He et al. 2017).
problem: beta_plane
grid:
  lower: [0.0, 0.0, 0.0]
  upper: [6.283185307179586, 6.283185307179586, 6.283185307179586]
  cells: [16, 16, 16]
  periodic: [true, false, false]
  order: 3
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
rotation: {f0: 2.0, beta: 0.1}
column: {pi_offset: 10.0, z_min: 0.25, z_start: 0.5, spacing: 0.5, per_cell: 2, z_end: 5.8904}
anomaly: {amplitude: 0.05, sigma: 0.8}
smoothing: {alpha: 0.7854, levels: 3, rtol: 1.0e-10}
time: {dt: 0.02, steps: 1500}
output: {every: 10}
