# The decisive paired factorial (igtbench ablate --config experiments/factorial.yaml, and the
# `factorial` stage of make reproduce-paper): does the predicted closest point matter? Every
# point model at the same N, S and margin, on the same movements, in every cell of
# N x eps_ub x scene; each variant is tested against the baseline's point model (hull_current)
# movement by movement: exact McNemar on collisions and margin breaches, two-sided Wilcoxon
# signed-rank on the continuous endpoints, Holm over all cells per endpoint (factorial.md,
# factorial.csv, factorial_<endpoint>.png).
#
# Scenes: the paper's (the table alone, close under the detector) and the clinical one (a
# patient on the table). Both start 0.150 m or more from every obstacle, above every margin
# here, so no run starts inside its margin (the stage refuses one that would).
# Movements: the paper scene's calibrated settings (experiments/paper.yaml), the same in every cell,
# with a seed of their own (4): drawn apart from Table III's (seed 2) and the tuning's (seed 1),
# which make reproduce-paper checks.
# Size: 200 paired movements per cell = 2 scenes x (4 N x 2 eps_ub x 5 point models + 2 eps_ub x
# 2 failure-policy variants at N = 16) x 200 = 17,600 runs (about 2.8 million simulated steps): a
# cluster's job (docs/performance.md: igtbench ablate ... --executor dask --scheduler HOST:8786).
# make reproduce-paper runs it on fewer movements (experiments/paper.yaml, factorial.count);
# --quick runs 2 movements at N = 4 and 16, eps_ub = 0.025.
movements: {count: 200, seed: 4, segments: 4, segment_duration_s: 4.0, speed_max_rad_s: 0.3}
N: [4, 8, 16, 30]
S: 1.8e+5
eps_ub: [0.005, 0.025]
scenes:
  paper: {robot: ../configs/robot/carm.yaml, scenario: ../configs/scenario/paper.yaml}
  clinical: {robot: ../configs/robot/carm.yaml, scenario: ../configs/scenario/clinical.yaml}
reference: hull_current
variants:
  hull_current: {controller: baseline}                                  # the paper's baseline
  link_current: {controller: baseline, params: {points: link_current}}  # its granularity, no future point
  link_current_future: {controller: predictive}                         # the paper's new controller
  hull_current_future: {controller: baseline, params: {points: hull_current_future}}
  link_future_at_predicted: {controller: predictive, params: {future_linearisation: predicted}}
  # The QP-failure policy, on the N = 16 slice: the point models above run the default policy,
  # recover; these two hold the previous plan instead (every baseline collision seen so far
  # followed a run of failed QPs). experiments/factorial_families.yaml crosses all three.
  hull_current_hold: {controller: baseline, params: {on_qp_failure: hold_plan}, N: [16]}  # against hull_current
  link_current_future_hold: {controller: predictive, params: {on_qp_failure: hold_plan}, N: [16], versus: link_current_future}
quick: {count: 2, eps_ub: [0.025], N: [4, 16]}
