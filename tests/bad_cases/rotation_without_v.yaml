problem: conveyor_belt
grid: {lower: [0, 0], upper: [6.28, 6.28], cells: [16, 16], periodic: [true, false]}
rotation: {f0: 1.0}
