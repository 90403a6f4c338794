# The virtual-operator study for the Franka Panda (configs/robot/panda.yaml, linear-velocity
# task): the operators steer the tool point to a target position. Speeds are in m/s, the
# tolerance in metres; the rest as configs/study.yaml. The turn through a via pose asks the
# closest point to move 5 cm on the hand (its fingers and housing are a tenth of the
# detector's size).
extends: study.yaml
tolerance_m: 0.01          # reached = the tool point within 1 cm of the target
population:
  gain_per_s: {low: 0.6, high: 2.0, log: true}       # stick speed per metre of position error
  delay_s: {low: 0.15, high: 0.40}
  noise_rad_s: {low: 0.002, high: 0.01}              # tremor [m/s], sd per component
  saturation_rad_s: {low: 0.05, high: 0.10}          # the stick's largest tool speed [m/s]
targets:
  count: 6
  limit_fraction: 0.8
  clearance_low_m: 0.03
  clearance_high_m: 0.07
  min_angle_rad: 0.5
  min_travel_m: 0.1        # targets at least 10 cm from the start position
  turn: true
  turn_shift_m: 0.05
  turn_path_clearance_m: 0.08
