problem: hydrostatic_column
column: {z_min: 0.0}
