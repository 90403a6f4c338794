# The search of the safety runs (results/safety/, make safety): Table II's with N held at the
# paper's 16, the same for the paper objective and the safe one. eps_ub's upper bound is 0.048 m,
# below the 0.05 m start clearance every scene of a family keeps, so every tuned margin can be
# evaluated on every held-out scene; the paper's baseline point (eps_ub 0.12 m) is moved to it.
calls: 16
n_initial_points: 6
acq_func: EI
random_state: 0
search:
  N: {low: 16, high: 16}
  S: {low: 1.0e+2, high: 1.0e+7}
  eps_ub: {low: 1.0e-3, high: 0.048}
initial_points:
  baseline: [[16, 1.1e+5, 0.048]]
  predictive: [[16, 1.8e+5, 5.2e-3]]
fixed: {}
