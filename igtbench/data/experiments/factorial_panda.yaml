# The paired factorial of the point models on a robot that is not a C-arm: the Franka Panda
# (configs/robot/panda.yaml, 7 joints, the tool point's linear velocity as the task, its self
# pairs constrained) working into a shelf (configs/scenario/panda_shelf.yaml). `make factorial
# ROBOT=panda` runs it into results/panda/. Same design as experiments/factorial.yaml: every
# point model at the same N, S and margin on the same movements, per cell of N x eps_ub, each
# tested against the baseline's point model (hull_current) movement by movement.
#
# Movements: 4 step inputs of 4 s of the tool velocity, each component uniform in +-0.1 m/s,
# seed 12 (the calibration below used seed 1). Calibration on 16 movements (seed 1) with the
# paper's parameters (baseline eps_ub 0.12, predictive 5.2 mm, N = 16):
#   panda_bench (table + one side board), 4 x 4 s, +-0.05 m/s: new t_ob 11 %, 0.25 switches/movement
#   panda_bench,                           4 x 4 s, +-0.10 m/s: new t_ob 12 %, 0.19 switches/movement
#   panda_bench,                           4 x 4 s, +-0.15 m/s: new t_ob 12 %, 0.25 switches/movement
#   panda_shelf (this scene),              4 x 4 s, +-0.10 m/s: new t_ob 15 %, 0.31 switches/movement
# (baseline d_ob 0.12 m, its margin, in every setting). The arm's tool spends far less time near an
# obstacle than the C-arm's detector (39 %): a translating hand turns little, so its closest point
# rarely jumps (docs/robots.md).
# Size: 2 point models (the paper's two: the baseline's per-hull current points against the new
# controller's per-link current and future points) x 2 N x 2 eps_ub x 200 movements = 1,600 runs
# (about 80 min on 2 cores). The C-arm's factorial also crosses the granularity (link_current,
# hull_current_future); add them here to separate the future point from the granularity on the
# arm (each 800 runs more).
movements: {count: 200, seed: 12, segments: 4, segment_duration_s: 4.0, speed_max_rad_s: 0.1, axes: 3}
N: [8, 16]
S: 1.8e+5
eps_ub: [0.005, 0.025]
scenes:
  panda_shelf: {robot: ../configs/robot/panda.yaml, scenario: ../configs/scenario/panda_shelf.yaml}
reference: hull_current
variants:
  hull_current: {controller: baseline}                                  # the paper's baseline
  link_current_future: {controller: predictive}                         # the paper's new controller
quick: {count: 2, eps_ub: [0.025], N: [8]}
