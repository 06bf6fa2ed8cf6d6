problem: hydrostatic_column
time: {dt: .nan}
