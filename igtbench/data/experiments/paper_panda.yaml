# The paper's pipeline on the Franka Panda (igtbench reproduce --pipeline experiments/paper_panda.yaml):
# the stages of experiments/paper.yaml, on the arm's cabinet scene (configs/scenario/panda_cabinet.yaml)
# with its tool-velocity movements (calibrated in experiments/panda_calibration.csv), the study of a
# tool-position task (configs/study_panda.yaml) and the arm's factorial. The controllers every
# stage runs are named here; any registered tunable controllers may replace them.
controllers: [baseline, predictive]
stages: [tuning, evaluation, study, factorial]
scene: {robot: ../configs/robot/panda.yaml, scenario: ../configs/scenario/panda_cabinet.yaml}
movements: {segments: 4, segment_duration_s: 5.0, speed_max_rad_s: 0.1, axes: 3}
tuning:
  count: 10
  seed: 1
  calls: 20
  n_initial_points: 6
  bo_seeds: [0, 1, 2]
  fixed_N: 16
  free_N: false
  t_c_weight: 0.0
evaluation:
  count: 60
  seed: 2
study:
  participants: 21
  trials: 6
  seed: 3
  config: ../configs/study_panda.yaml
factorial:
  config: factorial_panda.yaml
  count: 24
quick:
  tuning: {count: 2, calls: 3, n_initial_points: 1, bo_seeds: [0]}
  evaluation: {count: 3}
  study: {participants: 2, trials: 1}
