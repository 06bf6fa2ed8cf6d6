problem: hydrostatic_column
column: {z_start: 5.0}
