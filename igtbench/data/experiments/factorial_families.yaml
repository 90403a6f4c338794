# The paired factorial out of sample (igtbench ablate --config experiments/factorial_families.yaml):
# experiments/factorial.yaml's variants and cells on scenes drawn from both scene families
# instead of the two fixed scenes. Each family scene is 10 drawn scenes (seeds 303 and 304, drawn
# apart from the safety runs' tuning scenes, 101, and their held-out ones, 202), pooled under its
# name, every pair within one drawn scene. Every drawn scene starts 0.05 m or more from every
# obstacle, above both margins here.
# Movements: the calibrated settings, 20 per scene (400 paired movements per cell), seed 4 as the
# factorial's. Size: 20 scenes x 44 variant cells x 20 movements = 17,600 runs, a cluster's job
# (docs/performance.md); --quick runs 2 movements at N = 8 and 16, eps_ub = 0.025.
movements: {count: 20, seed: 4, segments: 4, segment_duration_s: 4.0, speed_max_rad_s: 0.3}
N: [4, 8, 16, 30]
S: 1.8e+5
eps_ub: [0.005, 0.025]
scenes:
  paper_family: {family: families/paper.yaml, count: 10, seed: 303}
  clinical_family: {family: families/clinical.yaml, count: 10, seed: 304}
reference: hull_current
variants:
  hull_current: {controller: baseline}
  link_current: {controller: baseline, params: {points: link_current}}
  link_current_future: {controller: predictive}
  hull_current_future: {controller: baseline, params: {points: hull_current_future}}
  link_future_at_predicted: {controller: predictive, params: {future_linearisation: predicted}}
  hull_current_brake: {controller: baseline, params: {on_qp_failure: brake}, N: [16]}
  link_current_future_brake: {controller: predictive, params: {on_qp_failure: brake}, N: [16], versus: link_current_future}
quick: {count: 2, eps_ub: [0.025], N: [8, 16]}
