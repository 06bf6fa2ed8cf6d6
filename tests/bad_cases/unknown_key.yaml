problem: hydrostatic_column
time: {dt: 0.01, stepz: 100}
