problem: hydrostatic_column
grid: {lower: [0.25], upper: [3.25], cells: [64], periodic: [true]}
