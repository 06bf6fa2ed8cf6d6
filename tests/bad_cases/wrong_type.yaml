problem: hydrostatic_column
time: {dt: fast}
