problem: hydrostatic_column
perturbation: {kind: velocity}
