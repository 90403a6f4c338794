# Plant mismatch as a factor (igtbench ablate --config experiments/plant_mismatch.yaml): the
# kinematic plant q_dot = u is exact, which flatters small margins. Each variant runs a point
# model on a plant the controller does not know (igtbench/sim/plant.py), and is tested against
# the same point model on the exact plant (versus), movement by movement:
#   lag      first-order actuator lag, time constant 0.1 s (one sample)
#   delay    the input reaches the joints one sample late
#   noise    joint-encoder noise, 1 mrad standard deviation per joint (about 0.5 mm at the
#            detector's edge), one seeded stream per movement
#   pose     the true table 2 mm higher than the controller's scene has it (the unsafe side:
#            the detector is above it)
# Margins: the factorial's two and the tuned predictive margin of Table II (1.3 mm), at the
# paper's N = 16, on the paper scene; the factorial's movements.
movements: {count: 200, seed: 2, segments: 4, segment_duration_s: 4.0, speed_max_rad_s: 0.3}
N: 16
S: 1.8e+5
eps_ub: [0.0013, 0.005, 0.025]
scenes:
  paper: {robot: ../configs/robot/carm.yaml, scenario: ../configs/scenario/paper.yaml}
reference: hull_current
variants:
  hull_current: {controller: baseline}
  hull_current_lag: {controller: baseline, plant: {actuator_lag_s: 0.1}}
  hull_current_delay: {controller: baseline, plant: {input_delay_samples: 1}}
  hull_current_noise: {controller: baseline, plant: {encoder_noise_rad: 0.001, seed: 11}}
  hull_current_pose: {controller: baseline, plant: {obstacle_offset_m: [0.0, 0.0, 0.002]}}
  link_current_future: {controller: predictive}
  link_current_future_lag: {controller: predictive, plant: {actuator_lag_s: 0.1}, versus: link_current_future}
  link_current_future_delay: {controller: predictive, plant: {input_delay_samples: 1}, versus: link_current_future}
  link_current_future_noise: {controller: predictive, plant: {encoder_noise_rad: 0.001, seed: 11}, versus: link_current_future}
  link_current_future_pose: {controller: predictive, plant: {obstacle_offset_m: [0.0, 0.0, 0.002]}, versus: link_current_future}
quick: {count: 2, eps_ub: [0.005]}
