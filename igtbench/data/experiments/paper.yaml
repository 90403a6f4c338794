# The paper's pipeline (Rassaerts et al., section V): tune each controller by Bayesian
# optimisation on 30 random movements, then evaluate both tuned controllers on 60 fresh
# movements (another seed), then run the virtual-operator study with the tuned controllers,
# then the equal-margin ablation. Every stage runs on the default (clinical) scene; the ablation
# also on the table-only scene.
# `make reproduce-paper` runs it; QUICK=1 runs the `quick` sizes.
tuning:
  count: 30          # tuning movements
  seed: 1
  calls: 40          # objective evaluations per controller
  n_initial_points: 10
  # The paper's Table I gives the computation time t_c a weight (0.05 in configs/metrics.yaml).
  # t_c is the one metric that does not repeat between runs, and the cost surface is flat
  # enough (most calls within 0.81-0.85) that its noise on a shared machine decided the tune:
  # two full runs with it gave different Table IIs. Tuned with t_c weight 0, the same seeds
  # give the same parameters and every number but t_c repeats; t_c is still measured and
  # reported in Table III.
  t_c_weight: 0.0
evaluation:
  count: 60
  seed: 2
study:               # virtual-operator study (Table III VR rows), configs/study.yaml otherwise
  participants: 21
  trials: 6
  seed: 3
ablation:            # the equal-margin ablation (its quick sizes under QUICK=1)
  run: true
  config: ablation.yaml   # relative to this file
quick:
  tuning: {count: 3, calls: 4, n_initial_points: 2}
  evaluation: {count: 4}
  study: {participants: 2, trials: 2}
