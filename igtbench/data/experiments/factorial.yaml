# The decisive paired factorial (igtbench ablate --config experiments/factorial.yaml): does the
# predicted closest point matter? Every point model at the same N, S and margin, on the same
# movements, in every cell of N x eps_ub x scene; each variant is tested against the baseline's
# point model (hull_current) movement by movement: exact McNemar on collisions and margin
# breaches, two-sided Wilcoxon signed-rank on the continuous endpoints, Holm over all cells per
# endpoint (factorial.md, factorial.csv, factorial_<endpoint>.png).
#
# The margins stay below both scenes' start clearance (clinical 0.098 m, table-only 0.585 m), so
# no run starts inside its margin. 200 paired movements per cell: 2 scenes x 4 N x 2 eps_ub x 5
# variants x 200 = 16,000 runs (about 1.6 million simulated steps: run it on a Dask cluster,
# docs/performance.md). --quick runs 4 movements at N = 4 and 16, eps_ub = 0.025.
movements: {count: 200, seed: 2}
N: [4, 8, 16, 30]
S: 1.8e+5
eps_ub: [0.005, 0.025]
scenes:
  clinical: {robot: ../configs/robot/carm.yaml, scenario: ../configs/scenario/clinical.yaml}
  table: {robot: ../configs/robot/carm_sid_max.yaml, scenario: ../configs/scenario/table.yaml}
reference: hull_current
variants:
  hull_current: {controller: baseline}                                  # the paper's baseline
  link_current: {controller: baseline, params: {points: link_current}}  # its granularity, no future point
  link_current_future: {controller: predictive}                         # the paper's new controller
  hull_current_future: {controller: baseline, params: {points: hull_current_future}}
  link_future_at_predicted: {controller: predictive, params: {future_linearisation: predicted}}
quick: {count: 4, eps_ub: [0.025], N: [4, 16]}
