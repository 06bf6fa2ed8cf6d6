problem: geostrophic_balance
grid: {lower: [0, 0], upper: [6.28, 6.28], cells: [16, 16], periodic: [true, false], velocity_components: 3}
