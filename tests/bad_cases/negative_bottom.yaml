problem: hydrostatic_column
grid: {lower: [-0.5], upper: [3.25], cells: [64], periodic: [false]}
