problem: two_oscillators
integrator: {name: euler}
