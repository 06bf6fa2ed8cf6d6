# The conveyor belt of Cotter & Reich §3.2.4 (Figs 3.1–3.2) at the paper's size:
# 128×128 grid on [0, 2π]² (periodic x, walls z), cubic B-splines, Δt = 0.01, α = 0.3927.
# The column of §3.2.4 repeated in x: particles on a lattice, 4 per cell in x and Z_k(0) =
# 1/2 + kΔz/4 for 1/2 < Z < 2π − Δz — 512 × 467 = 239 104 particles (the paper's 262 144 = 16
# per cell over the whole square; we keep the column's Z > 1/2 and leave z < 1/2 empty, with
# π⁰ = 10 + 1/max(z, 1/4)² on the grid nodes there, and keep the top cell empty: there the
# folded splines flatten ∂π⁰/∂z and balance would need θ far above z³/2).
# Heating near (3π/2, π), cooling near (π/2, π), smoothly switched on and off over T = 30.
problem: conveyor_belt
grid:
  lower: [0.0, 0.0]
  upper: [6.283185307179586, 6.283185307179586]
  cells: [128, 128]
  periodic: [true, false]
  order: 3
  balance: true   # split z among the ranks by particles per layer (z < 1/2 is empty)
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
column: {pi_offset: 10.0, z_min: 0.25, z_start: 0.5, spacing: 0.25, per_cell: 4, z_end: 6.2341}
# The smoother: the exact FFT-in-x + tridiagonal-in-z solve (a KSP preonly with a python PC;
# equal to multigrid at rtol 1e-14 to 1e-12, 0.16 ms per solve); -smoothing_solver mg gives
# the CG + geometric multigrid KSP (levels, rtol apply to it).
smoothing: {alpha: 0.3927, levels: 5, rtol: 1.0e-10, solver: fft}
heating:
  Q0: 1.0
  sigma: 0.5
  heat_centre: [4.71238898038469, 3.141592653589793]
  cool_centre: [1.5707963267948966, 3.141592653589793]
  period: 30.0
  profile: sin2
time: {dt: 0.01, steps: 3000}
output: {every: 10, field_times: [15.0, 30.0]}
