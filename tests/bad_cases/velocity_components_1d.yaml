problem: hydrostatic_column
grid: {velocity_components: 3}
