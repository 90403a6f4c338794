# Reference values of the paper, kept to print our numbers beside them.
# L. Rassaerts, E. Suichies, B. van de Vrande, M. Alonso, B. Meere, M. Chong, E. Torta,
# "Non-Conservative Obstacle Avoidance for Multi-Body Systems Leveraging Convex Hulls and
# Predicted Closest Points", TU Eindhoven and Philips IGT Systems Mechatronics.
# Table II (optimised MPC parameters) and Table III (simulation rows: mean, sd in brackets).
# The paper reports f_ps, f_vs and f_vt with unit [-]; its t-test row is 1 1 1 1 0 1.
table_ii:
  baseline: {N: 16, S: 1.1e+5, eps_ub: 1.2e-1}
  predictive: {N: 16, S: 1.8e+5, eps_ub: 5.2e-3}
table_iii_sim:
  t_test: {d_ob_m: 1, t_ob_pct: 1, f_ps_rad: 1, f_vs_rad_s2: 1, f_vt_rad_s: 0, t_c_ms: 1}
  baseline:
    mean: {d_ob_m: 1.3e-1, t_ob_pct: 0, f_ps_rad: 8.3e-2, f_vs_rad_s2: 3.3e-2, f_vt_rad_s: 4.9e-1, t_c_ms: 8.9}
    sd: {d_ob_m: 6.2e-2, t_ob_pct: 0, f_ps_rad: 8.2e-2, f_vs_rad_s2: 4.4e-2, f_vt_rad_s: 2.2e-1, t_c_ms: 1.5}
  predictive:
    mean: {d_ob_m: 6.9e-2, t_ob_pct: 43, f_ps_rad: 5.1e-2, f_vs_rad_s2: 1.7e-2, f_vt_rad_s: 4.6e-1, t_c_ms: 8.2}
    sd: {d_ob_m: 9.1e-2, t_ob_pct: 42, f_ps_rad: 2.6e-2, f_vs_rad_s2: 9.9e-3, f_vt_rad_s: 2.2e-1, t_c_ms: 8.7e-1}
table_iii_vr:
  t_test: {d_ob_m: 1, t_ob_pct: 1, f_ps_rad: 1, f_vs_rad_s2: 1, f_vt_rad_s: 0, t_c_ms: 1}
  baseline:
    mean: {d_ob_m: 4.1e-2, t_ob_pct: 1, f_ps_rad: 1.6e-1, f_vs_rad_s2: 5.3e-2, f_vt_rad_s: 1.4e-1, t_c_ms: 11.9}
    sd: {d_ob_m: 3.6e-2, t_ob_pct: 4, f_ps_rad: 3.2e-2, f_vs_rad_s2: 1.8e-2, f_vt_rad_s: 5.6e-2, t_c_ms: 1.3}
  predictive:
    mean: {d_ob_m: 1.6e-2, t_ob_pct: 17, f_ps_rad: 1.3e-1, f_vs_rad_s2: 4.3e-2, f_vt_rad_s: 1.2e-1, t_c_ms: 10.2}
    sd: {d_ob_m: 1.8e-2, t_ob_pct: 17, f_ps_rad: 3.3e-2, f_vs_rad_s2: 1.4e-2, f_vt_rad_s: 4.6e-2, t_c_ms: 8.3e-1}
  collisions_pct: {baseline: 6.3, predictive: 0.0}
