# The QP-failure policy as a factor (igtbench ablate --config experiments/failure_policy.yaml):
# what a step whose QP failed does, crossed with the point model at N in {8, 16}, on the paper
# scene at both margins of the factorial. Every policy variant is tested against the same point
# model holding its plan (hold_plan, named here; the default is recover): exact McNemar on
# collisions and breaches, the Wilcoxon signed-rank test on the collision depth, the time in
# contact and the time to leave it.
#   hold_plan  apply the previous plan's next input (brake once it is used up)
#   brake      brake at the limits at once
#   recover    solve the QP again with every violated distance row relaxed to "no closer than
#              braking leaves it" (always feasible), whose slack cost pushes back out
# Movements: the factorial's (experiments/factorial.yaml), the same in every cell.
movements: {count: 200, seed: 2, segments: 4, segment_duration_s: 4.0, speed_max_rad_s: 0.3}
N: [8, 16]
S: 1.8e+5
eps_ub: [0.005, 0.025]
scenes:
  paper: {robot: ../configs/robot/carm.yaml, scenario: ../configs/scenario/paper.yaml}
reference: hull_current
variants:
  hull_current: {controller: baseline, params: {on_qp_failure: hold_plan}}
  hull_current_brake: {controller: baseline, params: {on_qp_failure: brake}}
  hull_current_recover: {controller: baseline, params: {on_qp_failure: recover}}
  link_current_future: {controller: predictive, params: {on_qp_failure: hold_plan}}
  link_current_future_brake: {controller: predictive, params: {on_qp_failure: brake}, versus: link_current_future}
  link_current_future_recover: {controller: predictive, params: {on_qp_failure: recover}, versus: link_current_future}
quick: {count: 2, eps_ub: [0.005], N: [8]}
