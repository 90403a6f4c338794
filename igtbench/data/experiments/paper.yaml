# The paper's pipeline (Rassaerts et al., section V), on the paper's conditions: tune each
# controller by Bayesian optimisation, evaluate both tuned controllers on fresh movements (another
# seed), run the virtual-operator study with them, then the paired factorial of the point models
# (experiments/factorial.yaml). `make reproduce-paper` runs it; QUICK=1 runs the `quick` sizes.
#
# The scene: the paper tuned and evaluated "with the operating table as obstacle", and its new
# controller spent 43 % of the time within 2.5 cm of it. configs/scenario/paper.yaml puts the
# table close under the detector, parallel to its face, 0.155 m below it at the start (outside
# every margin tried; every stage refuses a margin above the start clearance).
scene: {robot: ../configs/robot/carm.yaml, scenario: ../configs/scenario/paper.yaml}
# The controllers every stage runs (any registered tunable ones), and the stages, in their order
# (the evaluation and the study run the tuned parameters).
controllers: [baseline, predictive]
stages: [tuning, evaluation, study, factorial]
# Calibration of the movements on that scene, with the paper's Table II parameters, 16 movements
# (seed 1), the t_ob of the new controller against the paper's 43 % and the baseline's d_ob
# against its 0.13 m (the same figures in experiments/paper_calibration.csv):
#   4 x 2.5 s, +-0.25 rad/s (the default): new t_ob 16 %, baseline d_ob 0.118 m
#   4 x 2.5 s, +-0.50 rad/s:               new t_ob 20 %, baseline d_ob 0.111 m
#   4 x 4.0 s, +-0.20 rad/s:               new t_ob 33 %, baseline d_ob 0.118 m
#   3 x 4.0 s, +-0.30 rad/s:               new t_ob 33 %, baseline d_ob 0.117 m
#   4 x 4.0 s, +-0.30 rad/s (chosen):      new t_ob 39 %, baseline d_ob 0.116 m
#   4 x 5.0 s, +-0.30 rad/s:               new t_ob 49 %, baseline d_ob 0.115 m
# Faster commands saturate at the joint velocity limits (0.3 rad/s), so the time near the table
# grows with the segments' length, not their speed. The baseline's d_ob stays at its 0.12 m
# margin less the soft slack in every setting: every movement here reaches the margin, while
# the paper's 0.13 m (sd 0.062) suggests that some of its movements never did.
movements: {segments: 4, segment_duration_s: 4.0, speed_max_rad_s: 0.3}
tuning:
  count: 10          # tuning movements
  seed: 1
  calls: 20          # objective evaluations per tune
  n_initial_points: 6
  bo_seeds: [0, 1, 2]  # one tune per optimiser seed (skopt random_state): Table II shows the spread
  fixed_N: 16        # Table II as the paper's: N at its value 16, S and eps_ub tuned (evaluated)
  free_N: true       # beside it: N tuned too, within configs/tuning.yaml's bounds
  # The paper's Table I gives the computation time t_c a weight (0.05 in configs/metrics.yaml).
  # t_c is the one metric that does not repeat between runs, and the cost surface is flat
  # enough that its noise on a shared machine decided the tune: two full runs with it gave
  # different Table IIs. Tuned with t_c weight 0, the same seeds give the same parameters and
  # every number but t_c repeats; t_c is still measured and reported in Table III.
  t_c_weight: 0.0
evaluation:
  count: 60
  seed: 2
study:               # virtual-operator study (Table III VR rows), configs/study.yaml otherwise
  participants: 21
  trials: 6
  seed: 3
factorial:           # the paired factorial of the point models (its quick sizes under QUICK=1)
  config: factorial.yaml   # relative to this file
  count: 24                # paired movements per cell here (the config's 200 is a cluster's job)
quick:
  tuning: {count: 2, calls: 3, n_initial_points: 1, bo_seeds: [0]}
  evaluation: {count: 3}
  study: {participants: 2, trials: 1}
