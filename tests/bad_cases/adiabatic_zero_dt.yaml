problem: varying_oscillator
time: {dt: 0.0}
