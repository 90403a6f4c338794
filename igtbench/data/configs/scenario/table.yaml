# Operating table as obstacle, without a patient: the table-only scene (with configs/robot/carm_sid_max.yaml).
# Top surface 0.20 m below the isocenter; its end 0.7 m past the
# isocenter toward the C-arc holder, inside the arc's opening (0.7 rather than 0.8 m so that a
# pure roll keeps about 0.1 m between the arc and the table end); the pedestal further along -x.
# Obstacles: one primitive (box, cylinder, arc_segment or hull) each, position in world
# metres, rpy (optional) in radians.
name: table
obstacles:
  - name: table_top
    box: {size: [2.8, 0.5, 0.06]}
    position: [-0.7, 0.0, -0.23]
    rpy: [0.0, 0.0, 0.0]
  - name: pedestal
    box: {size: [0.50, 0.36, 0.78]}
    position: [-1.05, 0.0, -0.65]
start_q: [0.0, 0.0, 0.0]
