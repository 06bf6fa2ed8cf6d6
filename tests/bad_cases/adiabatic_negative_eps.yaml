problem: two_oscillators
physics: {eps_min: -0.1}
