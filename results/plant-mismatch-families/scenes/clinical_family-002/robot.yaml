# resolved copy of configs/robot/carm.yaml (sha256 cfb7bc30ca45acc7a044e9ded8bff01bda93d3e0ad9b2074fefa7a4734390f01), kept with the run
name: azurion_like_carm
end_effector: detector
source_image_distance:
  link: detector
  axis:
  - 0.0
  - 0.0
  - 1.0
  nominal_m: 1.195
  range_m:
  - 0.89
  - 1.195
  value_m: 0.985
joints:
- name: q1_larm
  axis:
  - 0.0
  - 0.0
  - 1.0
  position_limits_rad:
  - -1.57
  - 1.57
  velocity_limit_rad_s: 0.3
  acceleration_limit_rad_s2: 0.5
  jerk_limit_rad_s3: 2.0
- name: q2_roll
  axis:
  - 1.0
  - 0.0
  - 0.0
  position_limits_rad:
  - -2.0
  - 2.0
  velocity_limit_rad_s: 0.3
  acceleration_limit_rad_s2: 0.5
  jerk_limit_rad_s3: 2.0
- name: q3_angulation
  axis:
  - 0.0
  - 1.0
  - 0.0
  position_limits_rad:
  - -1.0
  - 1.0
  velocity_limit_rad_s: 0.3
  acceleration_limit_rad_s2: 0.5
  jerk_limit_rad_s3: 2.0
links:
- name: larm
  after_joint: 1
  hulls:
  - name: beam_horizontal
    box:
      size:
      - 1.55
      - 0.3
      - 0.2
      chamfer: 0.02
    position:
    - 0.7
    - 0.0
    - 1.75
  - name: beam_vertical
    box:
      size:
      - 0.24
      - 0.3
      - 1.55
      chamfer: 0.02
    position:
    - 1.36
    - 0.0
    - 0.95
  - name: bearing
    cylinder:
      radius: 0.17
      length: 0.2
      sides: 16
    position:
    - 1.36
    - 0.0
    - 0.0
    rpy:
    - 0.0
    - 1.5707963267948966
    - 0.0
- name: holder
  after_joint: 2
  hulls:
  - name: carriage
    box:
      size:
      - 0.22
      - 0.3
      - 0.5
      chamfer: 0.03
    position:
    - 1.12
    - 0.0
    - 0.0
- name: carc
  after_joint: 3
  hulls:
  - name: arc_00
    arc_segment:
      radius_inner: 0.9
      radius_outer: 1.0
      width: 0.15
      angle_start_deg: -100.0
      angle_end_deg: -80.0
  - name: arc_01
    arc_segment:
      radius_inner: 0.9
      radius_outer: 1.0
      width: 0.15
      angle_start_deg: -80.0
      angle_end_deg: -60.0
  - name: arc_02
    arc_segment:
      radius_inner: 0.9
      radius_outer: 1.0
      width: 0.15
      angle_start_deg: -60.0
      angle_end_deg: -40.0
  - name: arc_03
    arc_segment:
      radius_inner: 0.9
      radius_outer: 1.0
      width: 0.15
      angle_start_deg: -40.0
      angle_end_deg: -20.0
  - name: arc_04
    arc_segment:
      radius_inner: 0.9
      radius_outer: 1.0
      width: 0.15
      angle_start_deg: -20.0
      angle_end_deg: 0.0
  - name: arc_05
    arc_segment:
      radius_inner: 0.9
      radius_outer: 1.0
      width: 0.15
      angle_start_deg: 0.0
      angle_end_deg: 20.0
  - name: arc_06
    arc_segment:
      radius_inner: 0.9
      radius_outer: 1.0
      width: 0.15
      angle_start_deg: 20.0
      angle_end_deg: 40.0
  - name: arc_07
    arc_segment:
      radius_inner: 0.9
      radius_outer: 1.0
      width: 0.15
      angle_start_deg: 40.0
      angle_end_deg: 60.0
  - name: arc_08
    arc_segment:
      radius_inner: 0.9
      radius_outer: 1.0
      width: 0.15
      angle_start_deg: 60.0
      angle_end_deg: 80.0
  - name: arc_09
    arc_segment:
      radius_inner: 0.9
      radius_outer: 1.0
      width: 0.15
      angle_start_deg: 80.0
      angle_end_deg: 100.0
  - name: detector_mount
    hull:
      vertices:
      - - -0.24
        - -0.07
        - 0.86
      - - -0.12
        - -0.07
        - 0.96
      - - -0.24
        - 0.07
        - 0.86
      - - -0.12
        - 0.07
        - 0.96
      - - -0.1
        - -0.1
        - 0.54
      - - 0.06
        - -0.1
        - 0.54
      - - -0.1
        - 0.1
        - 0.54
      - - 0.06
        - 0.1
        - 0.54
  - name: tube_mount
    hull:
      vertices:
      - - -0.24
        - -0.07
        - -0.86
      - - -0.12
        - -0.07
        - -0.96
      - - -0.24
        - 0.07
        - -0.86
      - - -0.12
        - 0.07
        - -0.96
      - - -0.12
        - -0.1
        - -0.97
      - - 0.02
        - -0.1
        - -0.97
      - - -0.12
        - 0.1
        - -0.97
      - - 0.02
        - 0.1
        - -0.97
- name: detector
  after_joint: 3
  hulls:
  - name: housing
    box:
      size:
      - 0.5
      - 0.5
      - 0.15
      chamfer: 0.03
    position:
    - 0.0
    - 0.0
    - 0.46
  - name: lift
    box:
      size:
      - 0.12
      - 0.18
      - 0.3
      chamfer: 0.01
    position:
    - -0.02
    - 0.0
    - 0.685
- name: tube
  after_joint: 3
  hulls:
  - name: housing
    cylinder:
      radius: 0.15
      length: 0.4
      sides: 16
    position:
    - 0.0
    - 0.0
    - -0.83
    rpy:
    - 1.5707963267948966
    - 0.0
    - 0.0
  - name: collimator
    box:
      size:
      - 0.26
      - 0.26
      - 0.12
      chamfer: 0.01
    position:
    - 0.0
    - 0.0
    - -0.62
