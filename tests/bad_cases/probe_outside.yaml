problem: hydrostatic_column
probes: [{z: 4.0, dz: 1.0e-4}]
