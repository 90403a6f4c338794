# Table I of the paper: weights of the six metrics in the Bayesian-optimisation cost, with the
# scales that make each metric dimensionless (cost term = weight * metric / scale; t_ob enters
# as 1 - t_ob / 100). The scales are fixed values of the order of the paper's Table III means,
# so every term is O(1). A collision adds collision_penalty.
d_min_m: 0.025
collision_penalty: 10.0
weights:
  d_ob_m: 0.2
  t_ob_pct: 0.1
  f_ps_rad: 0.2
  f_vs_rad_s2: 0.25
  f_vt_rad_s: 0.2
  t_c_ms: 0.05
scales:
  d_ob_m: 0.1
  f_ps_rad: 0.05
  f_vs_rad_s2: 0.05
  f_vt_rad_s: 0.5
  t_c_ms: 10.0
