problem: hydrostatic_column
grid: {cells: [60]}
smoothing: {levels: 4}
