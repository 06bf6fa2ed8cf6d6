problem: hydrostatic_column
perturbation: {kind: wobble, amplitude: 0.1}
