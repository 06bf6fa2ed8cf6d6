problem: conveyor_belt
grid: {lower: [0, 0], upper: [6.28, 6.28], cells: [16, 16], periodic: [true, false], velocity_components: 3}
rotation: {f0: 1.0, beta: 0.1}
