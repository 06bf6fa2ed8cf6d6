problem: hydrostatic_column
time: {steps: 10.5}
