problem: hydrostatic_column
physics: {cp: 287.0, R: 287.0, kappa: null}
