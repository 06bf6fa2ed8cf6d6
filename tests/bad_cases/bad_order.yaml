problem: hydrostatic_column
grid: {order: 5}
