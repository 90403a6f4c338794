# Plant mismatch on drawn scenes (igtbench ablate --config experiments/plant_mismatch_families.yaml;
# make plant-mismatch SCENES=families): experiments/plant_mismatch.yaml ran the plant factor on the one
# paper scene; here it is crossed with both out-of-sample families that reach obstacles the paper
# scene lacks (drapes and boxes under the detector's path). Each family is 10 drawn scenes, drawn
# apart from every other stage's scenes (seeds 305 and 306; the safety runs tune on 101 and hold
# out 202, the factorial draws 303 and 304), pooled under its name, every pair within one scene.
#   lag      first-order actuator lag, time constant 0.1 s (one sample)
#   pose     the true obstacles 2 mm higher than the controller's scene has them (the unsafe
#            side: the detector is above them)
# Margins: the tuned predictive margin of Table II (1.3 mm) and the factorial's 5 mm, at N = 16.
# Every mismatched variant is tested against the same point model on the exact plant (versus),
# every point model against hull_current. The failure policy is the default (recover).
# Movements: 10 per scene, seed 5 (no other stage uses it). Size: 20 scenes x 6 variants x
# 2 margins x 10 movements = 2,400 runs; --quick runs 2 movements at 5 mm.
movements: {count: 10, seed: 5, segments: 4, segment_duration_s: 4.0, speed_max_rad_s: 0.3}
N: 16
S: 1.8e+5
eps_ub: [0.0013, 0.005]
scenes:
  clinical_family: {family: families/clinical.yaml, count: 10, seed: 305}
  stress_family: {family: families/stress.yaml, count: 10, seed: 306}
reference: hull_current
variants:
  hull_current: {controller: baseline}
  hull_current_lag: {controller: baseline, plant: {actuator_lag_s: 0.1}}
  hull_current_pose: {controller: baseline, plant: {obstacle_offset_m: [0.0, 0.0, 0.002]}}
  link_current_future: {controller: predictive}
  link_current_future_lag: {controller: predictive, plant: {actuator_lag_s: 0.1}, versus: link_current_future}
  link_current_future_pose: {controller: predictive, plant: {obstacle_offset_m: [0.0, 0.0, 0.002]}, versus: link_current_future}
quick: {count: 2, eps_ub: [0.005]}
