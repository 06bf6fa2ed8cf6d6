problem: hydrostatic_column
grid: {upper: [0.1]}
