# E_os/ω when θ is a slow parameter (§3.2.3, issue 8; docs/adiabatic_balance.md): the probe
# column of column_probe_heating.yaml, but heated with a prescribed θ tendency, dθ/dt = Q
# (heating.rate: theta) instead of (3.7)'s Q/π: the probe's θ then grows at the same rate all
# along its orbit, the picture in which the paper proposes E_os/ω as the adiabatic invariant.
# Over the ramp T = 200 its θ rises 0.5 → 2.8, it rises to z ≈ 1.78 and ω falls 25 %.  The
# Gaussian is 10⁴ wide (uniform to 1e-9 over the orbit: at σ = 100 its slope alone moves the
# action by 9e-6) and the cooling centre far away; 128 cells (the spline curvature's offset of
# E_os/ω against the orbit's action is −1.65e-3 at 64) with Δt = 0.005 (the acoustic limit
# here; 0.01 blows up).  scripts/study_eos.py sweeps T and the ramp's profile (Q0·T fixed).
problem: hydrostatic_column
grid: {lower: [0.25], upper: [3.25], cells: [128], periodic: [false], order: 3}
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
column: {pi_offset: 10.0, z_start: 0.5, spacing: 0.25, z_end: 2.5, balance_correction: true}
probes:
  - {z: 1.0, dz: 0.06}
heating: {Q0: 0.023, sigma: 10000.0, heat_centre: [1.5], cool_centre: [1000000.0],
          period: 200.0, profile: sin2, targets: probes, rate: theta}
time: {dt: 0.005, steps: 50000}
output: {every: 200}
