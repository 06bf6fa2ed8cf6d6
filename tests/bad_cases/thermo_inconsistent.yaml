problem: hydrostatic_column
physics: {g: 9.81, cp: 1004.5, R: 287.0, p0: 100000.0}
