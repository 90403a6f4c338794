# Equal-margin ablation (igtbench ablate): every variant at
# the same N and S, at each eps_ub (= d_lb, the soft margin), on each scene, on the same
# movements (seed 2: the evaluation's). eps_ub runs from the paper's tuned predictive margin
# (5.2e-3) to its tuned baseline margin (0.12). Scene paths are relative to this file.
movements: {count: 30, seed: 2}
N: 16
S: 1.8e+5
eps_ub: [5.2e-3, 0.01, 0.025, 0.05, 0.12]
scenes:
  clinical: {robot: ../configs/robot/carm.yaml, scenario: ../configs/scenario/clinical.yaml}
  table: {robot: ../configs/robot/carm_sid_max.yaml, scenario: ../configs/scenario/table.yaml}
variants:
  baseline: {controller: baseline}
  predictive: {controller: predictive}
  # Beyond the paper: the future points' distances linearised at their predicted configuration.
  predictive_lin_future: {controller: predictive, params: {future_linearisation: predicted}}
quick: {count: 2, eps_ub: [5.2e-3, 0.05]}
