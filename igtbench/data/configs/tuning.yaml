# Bayesian optimisation of (N, S, eps_ub) per controller (paper section V-B, Table II).
# The objective is the mean Table I weighted cost over the tuning movements. Its weights and
# metric scales live in one place, configs/metrics.yaml (tune --metrics-config to change them),
# so that tune and evaluate always score runs alike.
calls: 40                 # objective evaluations, initial points included
n_initial_points: 10      # random points before the GP takes over (initial_points count too)
acq_func: EI              # skopt acquisition: EI, PI, LCB or gp_hedge
random_state: 0
search:
  N: {low: 4, high: 30}                 # integer
  S: {low: 1.0e+2, high: 1.0e+7}          # log-uniform
  eps_ub: {low: 1.0e-3, high: 0.15}     # log-uniform [m]; at most the scenes' start clearance (0.150 m): no run starts inside its margin
# Evaluated first, in this order: the paper's tuned values, as a reference the optimiser has to beat.
initial_points:
  baseline: [[16, 1.1e+5, 0.12]]
  predictive: [[16, 1.8e+5, 5.2e-3]]
# Other controller parameters held fixed during the tune (keys of ControllerParams).
fixed: {}
