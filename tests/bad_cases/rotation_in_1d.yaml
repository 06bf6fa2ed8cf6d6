problem: hydrostatic_column
rotation: {f0: 1.0}
