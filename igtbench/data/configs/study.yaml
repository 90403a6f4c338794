# Virtual-operator study (paper section V-C, Table III VR rows): a seeded population of
# simulated joystick operators, each doing every trial with both controllers. See
# igtbench/sim/operators.py for the operator model.
participants: 21
trials: 6
seed: 3
tolerance_rad: 0.035      # let go / target reached within 2 degrees of the target orientation
hold_s: 0.5               # reached = within the tolerance for this long
max_duration_s: 25.0      # a trial that has not reached its target by then ends unfinished
population:               # per participant, uniform (log-uniform where log: true)
  gain_per_s: {low: 0.6, high: 2.0, log: true}       # stick speed per rad of orientation error
  delay_s: {low: 0.15, high: 0.40}                   # reaction time
  noise_rad_s: {low: 0.005, high: 0.03}              # tremor, sd per component
  saturation_rad_s: {low: 0.15, high: 0.30}          # how far they push the stick at most
targets:                  # one target per trial, shared by all participants
  count: 6
  limit_fraction: 0.8
  clearance_low_m: 0.03   # the target pose is 3-7 cm from an obstacle (the patient, on the
                          # clinical scene): the direct path ends close
  clearance_high_m: 0.07  # to it, and an overshoot heads into it
  min_angle_rad: 0.5
  # The paper's precondition: each trial first turns the detector through a via pose as close as
  # a target, from which the straight path to the target stays within 8 cm of an obstacle while
  # the closest point on the robot moves at least 0.2 m across the detector.
  turn: true
  turn_shift_m: 0.2
  turn_path_clearance_m: 0.08
