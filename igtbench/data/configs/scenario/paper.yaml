# The paper's conditions (Rassaerts et al., section V: tuned and evaluated "with the operating
# table as obstacle"; the new controller spent 43 % of the time within 2.5 cm of it): the table
# alone, raised on its column close under the detector and parallel to its face. With the robot
# of configs/robot/carm.yaml (SID 0.985 m, face 0.175 m above the isocenter) the table top is at
# z = +0.02 m, so the detector starts 0.155 m above it: outside every margin the experiments test
# (up to 0.12 m). Every rotation of the C-arc about the isocenter tips a detector edge toward the
# table, so a joystick movement meets it within a few tenths of a radian, as in the paper.
# The movement speeds of this scene's experiments were calibrated on it (experiments/paper.yaml).
name: paper
obstacles:
  - name: table_top
    box: {size: [2.8, 0.5, 0.06]}
    position: [-0.7, 0.0, -0.01]
  - name: pedestal
    box: {size: [0.50, 0.36, 0.78]}
    position: [-1.05, 0.0, -0.43]
start_q: [0.0, 0.0, 0.0]
