# The paired factorial of the point models on a robot that is not a C-arm: the Franka Panda
# (configs/robot/panda.yaml, 7 joints, the tool point's linear velocity as the task with tracking
# weight 5, its self pairs constrained) with its hand in a cabinet
# (configs/scenario/panda_cabinet.yaml). `make factorial ROBOT=panda` runs it into results/panda/.
# Same design as experiments/factorial.yaml: every point model at the same N, S and margin on the
# same movements, per cell of N x eps_ub, each tested against the baseline's point model
# (hull_current) movement by movement.
#
# Movements: 4 step inputs of 5 s of the tool velocity, each component uniform in +-0.1 m/s,
# seed 12. Calibration (seed 1, the paper's parameters: predictive eps_ub 5.2 mm, N = 16): the
# predictive controller spends 37 % of the time within 25 mm of an obstacle (median 42 %) and its
# closest points switch 6.2 times per movement (26 of 32 movements at least once), against the
# C-arm's 39 % (experiments/panda_calibration.csv, docs/robots.md).
# Size: 5 point models x 2 N x 2 eps_ub x 200 movements = 4,000 runs: the paper's two, and as in
# the C-arm's factorial each axis apart (link_current: the new controller's granularity without its
# future point; hull_current_future: the baseline's granularity with it) and the future point
# linearised at its predicted configuration (link_future_at_predicted).
movements: {count: 200, seed: 12, segments: 4, segment_duration_s: 5.0, speed_max_rad_s: 0.1, axes: 3}
N: [8, 16]
S: 1.8e+5
eps_ub: [0.005, 0.025]
scenes:
  panda_cabinet: {robot: ../configs/robot/panda.yaml, scenario: ../configs/scenario/panda_cabinet.yaml}
reference: hull_current
variants:
  hull_current: {controller: baseline}                                  # the paper's baseline
  link_current_future: {controller: predictive}                         # the paper's new controller
  link_current: {controller: baseline, params: {points: link_current}}  # its granularity, no future point
  hull_current_future: {controller: baseline, params: {points: hull_current_future}}
  link_future_at_predicted: {controller: predictive, params: {future_linearisation: predicted}}
quick: {count: 2, eps_ub: [0.025], N: [8]}
