problem: hydrostatic_column
grid: {lower: [], upper: [], cells: [], periodic: []}
