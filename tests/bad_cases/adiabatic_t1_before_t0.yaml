problem: two_oscillators
time: {t0: 10.0, t1: -10.0}
