problem: hydrostatic_column
output: {every: 0}
