grid: {cells: [64]}
