problem: hydrostatic_column
time: {dt: -0.01}
