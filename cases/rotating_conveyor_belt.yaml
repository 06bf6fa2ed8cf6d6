# The conveyor belt in 3D with rotation: [0, 2π]³, periodic x and y, walls in z, 32×32×36
# cells, 2×2×2 particles per cell: 64 × 64 × 64 = 262 144 particles (the paper's K).
# Heating near (3π/2, π, π), cooling near (π/2, π, π), switched on and off over T = 30 (sin²);
# f0 = 1.  With rotation the flow returns to a balanced vortex, not to rest: the adiabatic
# return is E_ag(T)/max E_ag (summary: ageostrophic_energy_return); -rotation_f0 0 gives the
# non-rotating return E_kin(T)/max E_kin (kinetic_return) as in 2D.
problem: conveyor_belt
grid:
  lower: [0.0, 0.0, 0.0]
  upper: [6.283185307179586, 6.283185307179586, 6.283185307179586]
  cells: [32, 32, 36]
  periodic: [true, true, false]
  order: 3
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
rotation: {f0: 1.0}
column: {pi_offset: 10.0, z_min: 0.25, z_start: 0.5, spacing: 0.5, per_cell: 2, z_end: 6.1087}
smoothing: {alpha: 0.3927, levels: 3, rtol: 1.0e-10, solver: fft}  # exact; mg: 24.0 → 17.7 ms/step at 2 ranks
heating:
  Q0: 1.0
  sigma: 0.5
  heat_centre: [4.71238898038469, 3.141592653589793, 3.141592653589793]
  cool_centre: [1.5707963267948966, 3.141592653589793, 3.141592653589793]
  period: 30.0
  profile: sin2
time: {dt: 0.02, steps: 1500}
output: {every: 10, field_times: [15.0, 30.0]}
