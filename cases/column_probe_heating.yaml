# E_os/ω under slow heating (§3.2.3, issue 8; docs/adiabatic_balance.md): the §3.2.4 column at
# rest with one massless probe displaced by 0.06 from its equilibrium at z = 1 (ω = √(3g/z) ≈
# 1.73), heated alone (heating.targets: probes; the Gaussian is 10⁴ wide, so uniform) over a
# ramp of T = 200 with sin²: its θ rises 5.6×, it rises to z ≈ 1.76 and ω falls 25 %.  The
# column stays exactly at rest, so the probe is a single oscillator whose frequency changes
# slowly; scripts/study_eos.py sweeps T and the ramp's profile (Q0·T kept fixed).
problem: hydrostatic_column
grid: {lower: [0.25], upper: [3.25], cells: [64], periodic: [false], order: 3}
physics: {g: 1.0, cp: 1.0, R: 1.0, kappa: 1.0, p0: 1.0}
column: {pi_offset: 10.0, z_start: 0.5, spacing: 0.25, z_end: 2.5, balance_correction: true}
probes:
  - {z: 1.0, dz: 0.06}
heating: {Q0: 0.235, sigma: 10000.0, heat_centre: [1.5], cool_centre: [1000000.0],
          period: 200.0, profile: sin2, targets: probes}
time: {dt: 0.01, steps: 25000}
output: {every: 100}
