# The paired factorial out of sample, with the QP-failure policy as a factor
# (igtbench ablate --config experiments/factorial_families.yaml; make factorial):
# the five point models, and the QP-failure policy crossed with the paper's two, on scenes drawn
# from both scene families instead of the fixed paper scene. Each family is 10 drawn scenes
# (seeds 303 and 304, drawn apart from the safety runs' tuning scenes, 101, and their held-out
# ones, 202), pooled under its name, every pair within one drawn scene. Every drawn scene starts
# 0.05 m or more from every obstacle, above both margins here.
# Every variant names its policy, so the design does not move with the default:
#   hold_plan  apply the previous plan's next input (brake once it is used up)
#   brake      brake at the limits at once
#   recover    solve the QP again with every violated distance row relaxed to "no closer than
#              braking leaves it" (always feasible), whose slack cost pushes back out
# Every policy variant is tested against the same point model holding its plan; every point
# model against hull_current.
# Movements: the calibrated settings, 10 per scene (100 paired movements per family and cell),
# seed 4 as the factorial's. Size: 20 scenes x 9 variants x 4 cells x 10 movements = 7,200 runs;
# --quick runs 2 movements at N = 8, eps_ub = 0.005.
movements: {count: 10, seed: 4, segments: 4, segment_duration_s: 4.0, speed_max_rad_s: 0.3}
N: [8, 16]
S: 1.8e+5
eps_ub: [0.005, 0.025]
scenes:
  paper_family: {family: families/paper.yaml, count: 10, seed: 303}
  clinical_family: {family: families/clinical.yaml, count: 10, seed: 304}
reference: hull_current
variants:
  hull_current: {controller: baseline, params: {on_qp_failure: hold_plan}}
  link_current: {controller: baseline, params: {points: link_current, on_qp_failure: hold_plan}}
  link_current_future: {controller: predictive, params: {on_qp_failure: hold_plan}}
  hull_current_future: {controller: baseline, params: {points: hull_current_future, on_qp_failure: hold_plan}}
  link_future_at_predicted: {controller: predictive, params: {future_linearisation: predicted, on_qp_failure: hold_plan}}
  hull_current_brake: {controller: baseline, params: {on_qp_failure: brake}}
  hull_current_recover: {controller: baseline, params: {on_qp_failure: recover}}
  link_current_future_brake: {controller: predictive, params: {on_qp_failure: brake}, versus: link_current_future}
  link_current_future_recover: {controller: predictive, params: {on_qp_failure: recover}, versus: link_current_future}
quick: {count: 2, eps_ub: [0.005], N: [8]}
