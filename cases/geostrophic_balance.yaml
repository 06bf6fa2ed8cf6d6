# A geostrophically and hydrostatically balanced 2.5D slice (§3.2.3): positions (x, z),
# velocity (u, v, w), f-plane f0 = 2.  π⁰ = 10 + (1 + ε cos x)/z²; θ from (3.15), v = v_g of
# (3.13) as Scovel's kick/gyrate/kick holds it (f_eff = (2/Δt) tan(fΔt/2)), u = w = 0: an
# exact steady state of the discrete system (E_ag at round-off).  Switch heating on with
# -heating_Q0 0.5 -heating_profile bump, or add an inertial oscillation with -geostrophic_u0.
problem: geostrophic_balance
grid:
  lower: [0.0, 0.0]
  upper: [6.283185307179586, 6.283185307179586]
  cells: [64, 64]
  periodic: [true, false]
  order: 3
  velocity_components: 3
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
rotation: {f0: 2.0}
column: {pi_offset: 10.0, z_min: 0.25, z_start: 0.5, spacing: 0.25, per_cell: 4, z_end: 6.1850}
geostrophic: {amplitude: 0.05, kx: 1, u0: 0.0}
smoothing: {alpha: 0.19635, levels: 4, rtol: 1.0e-10}
heating: {Q0: 0.0, sigma: 0.5, period: 30.0, profile: bump}
time: {dt: 0.01, steps: 3000}
output: {every: 10}
