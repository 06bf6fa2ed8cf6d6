problem: hydrostatic_column
perturbation: {kind: displacement, amplitude: 5.0}
