problem: hydrostatic_column
solver: {type: cg}
