problem: hydrostatic_column
grid: {cells: [99999999999999999999]}
