# configs/metrics.yaml with the computation time t_c at weight 0, as make reproduce-paper tunes
# (t_c is the one metric that does not repeat between runs).
# Table I of the paper: weights of the six metrics in the Bayesian-optimisation cost, with the
# scales that make each metric dimensionless. Each metric's default weight and scale live with its
# definition (the registry in igtbench/experiments/metrics.py); this file repeats them so that
# they can be read and changed in one place, and any it leaves out keep the registry's (cost term = weight * metric / scale; t_ob enters
# as 1 - t_ob / 100). The scales are fixed values of the order of typical means, so every term
# is O(1): d_ob, f_vt and t_c of the paper's Table III; f_ps and f_vs (igtbench/experiments/metrics.py:
# the detector driven back against the stick, joint-acceleration reversals) are zero for a
# smooth run, so their scales are the values of a clearly unsmooth one on the clinical scene:
# 0.05 rad driven back per 10 s movement (the paper-parameter baseline, which starts inside its
# 0.12 m margin, is driven back by about 0.4 rad), and 0.01 rad/s^2 of reversals (smooth
# controllers score 1-3e-3, a run that chatters at +-0.02 rad/s about 0.2). A collision adds
# collision_penalty.
d_min_m: 0.025
collision_penalty: 10.0
weights:
  d_ob_m: 0.2
  t_ob_pct: 0.1
  f_ps_rad: 0.2
  f_vs_rad_s2: 0.25
  f_vt_rad_s: 0.2
  t_c_ms: 0.0
scales:
  d_ob_m: 0.1
  f_ps_rad: 0.05
  f_vs_rad_s2: 0.01
  f_vt_rad_s: 0.5
  t_c_ms: 10.0
