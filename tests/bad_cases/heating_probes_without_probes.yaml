problem: hydrostatic_column
heating: {Q0: 0.1, heat_centre: [1.0], cool_centre: [2.0], targets: probes}
