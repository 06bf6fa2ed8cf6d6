problem: hydrostatic_column
physics: {cp: .inf}
