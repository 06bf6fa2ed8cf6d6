problem: beta_plane
grid: {lower: [0, 0, 0], upper: [6.28, 6.28, 6.28], cells: [8, 8, 16], periodic: [true, true, false]}
rotation: {f0: 1.0, beta: 0.1}
