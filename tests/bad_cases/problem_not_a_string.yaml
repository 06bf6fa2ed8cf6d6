problem: [hydrostatic_column]
