problem: hydrostatic_column
grid: {lower: [0.25, 0.0], upper: [3.25], cells: [64], periodic: [false]}
