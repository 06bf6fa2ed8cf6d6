problem: hydrostatic_colum
