# Azurion-like ceiling-mounted C-arm (parametric model; no CAD of the real system is public).
# World frame: origin at the isocenter, z up, x along the table (the table extends toward -x).
# All three joint axes pass through the isocenter. Hull poses are given at q = 0, where every
# link frame equals the world frame. Units: metres and radians.
#   q1  L-arm rotation about the vertical axis
#   q2  C-arc rotation (roll, LAO/RAO) about the axis that is x at q1 = 0
#   q3  angulation (CRAN/CAUD, orbital slide) about the axis perpendicular to the C-arc plane
# Rotation of the C-arc: R(q) = Rz(q1) Rx(q2) Ry(q3).
name: azurion_like_carm
end_effector: detector
# Source-image distance: the detector housing slides along the source-detector axis (z at q = 0).
# Its hulls below are drawn at the largest SID, 1.195 m (face 0.385 m above the isocenter, the
# focal spot 0.81 m below it); the Azurion's flat detector travels over about 0.89-1.195 m.
# Clinicians bring the detector down toward the patient to limit scatter and magnification: at
# 0.985 m its face is 0.175 m above the isocenter, 0.153 m over the patient of
# configs/scenario/clinical.yaml (outside every margin the experiments test, up to 0.12 m, so no
# run starts inside its own margin).
source_image_distance:
  link: detector
  axis: [0.0, 0.0, 1.0]
  nominal_m: 1.195
  range_m: [0.89, 1.195]
  value_m: 0.985
joints:
  - name: q1_larm
    axis: [0.0, 0.0, 1.0]
    position_limits_rad: [-1.57, 1.57]
    velocity_limit_rad_s: 0.3
    acceleration_limit_rad_s2: 0.5
    jerk_limit_rad_s3: 2.0
  - name: q2_roll
    axis: [1.0, 0.0, 0.0]
    position_limits_rad: [-2.0, 2.0]
    velocity_limit_rad_s: 0.3
    acceleration_limit_rad_s2: 0.5
    jerk_limit_rad_s3: 2.0
  - name: q3_angulation
    axis: [0.0, 1.0, 0.0]
    position_limits_rad: [-1.0, 1.0]
    velocity_limit_rad_s: 0.3
    acceleration_limit_rad_s2: 0.5
    jerk_limit_rad_s3: 2.0
links:
  # L-arm: a horizontal beam from the ceiling pivot above the isocenter out to +x, and a
  # vertical beam down to the roll bearing on the x axis.
  - name: larm
    after_joint: 1
    hulls:
      - name: beam_horizontal
        box: {size: [1.55, 0.30, 0.20], chamfer: 0.02}
        position: [0.70, 0.0, 1.75]
      - name: beam_vertical
        box: {size: [0.24, 0.30, 1.55], chamfer: 0.02}
        position: [1.36, 0.0, 0.95]
      - name: bearing
        cylinder: {radius: 0.17, length: 0.20, sides: 16}
        position: [1.36, 0.0, 0.0]
        rpy: [0.0, 1.5707963267948966, 0.0]
  # C-arc holder (carriage): turns with the roll, grips the arc at its middle.
  - name: holder
    after_joint: 2
    hulls:
      - name: carriage
        box: {size: [0.22, 0.30, 0.50], chamfer: 0.03}
        position: [1.12, 0.0, 0.0]
  # C-arc: mean radius 0.95 m through 200 degrees around the +x side, in 10 convex segments,
  # plus the mounts of the detector (top end) and of the tube (bottom end).
  - name: carc
    after_joint: 3
    hulls:
      - name: arc_00
        arc_segment: {radius_inner: 0.90, radius_outer: 1.00, width: 0.15, angle_start_deg: -100.0, angle_end_deg: -80.0}
      - name: arc_01
        arc_segment: {radius_inner: 0.90, radius_outer: 1.00, width: 0.15, angle_start_deg: -80.0, angle_end_deg: -60.0}
      - name: arc_02
        arc_segment: {radius_inner: 0.90, radius_outer: 1.00, width: 0.15, angle_start_deg: -60.0, angle_end_deg: -40.0}
      - name: arc_03
        arc_segment: {radius_inner: 0.90, radius_outer: 1.00, width: 0.15, angle_start_deg: -40.0, angle_end_deg: -20.0}
      - name: arc_04
        arc_segment: {radius_inner: 0.90, radius_outer: 1.00, width: 0.15, angle_start_deg: -20.0, angle_end_deg: 0.0}
      - name: arc_05
        arc_segment: {radius_inner: 0.90, radius_outer: 1.00, width: 0.15, angle_start_deg: 0.0, angle_end_deg: 20.0}
      - name: arc_06
        arc_segment: {radius_inner: 0.90, radius_outer: 1.00, width: 0.15, angle_start_deg: 20.0, angle_end_deg: 40.0}
      - name: arc_07
        arc_segment: {radius_inner: 0.90, radius_outer: 1.00, width: 0.15, angle_start_deg: 40.0, angle_end_deg: 60.0}
      - name: arc_08
        arc_segment: {radius_inner: 0.90, radius_outer: 1.00, width: 0.15, angle_start_deg: 60.0, angle_end_deg: 80.0}
      - name: arc_09
        arc_segment: {radius_inner: 0.90, radius_outer: 1.00, width: 0.15, angle_start_deg: 80.0, angle_end_deg: 100.0}
      - name: detector_mount
        hull:
          vertices: [[-0.24, -0.07, 0.86], [-0.12, -0.07, 0.96], [-0.24, 0.07, 0.86], [-0.12, 0.07, 0.96],
                     [-0.10, -0.10, 0.54], [0.06, -0.10, 0.54], [-0.10, 0.10, 0.54], [0.06, 0.10, 0.54]]
      - name: tube_mount
        hull:
          vertices: [[-0.24, -0.07, -0.86], [-0.12, -0.07, -0.96], [-0.24, 0.07, -0.86], [-0.12, 0.07, -0.96],
                     [-0.12, -0.10, -0.97], [0.02, -0.10, -0.97], [-0.12, 0.10, -0.97], [0.02, 0.10, -0.97]]
  # Flat detector (the end effector), drawn at the nominal SID of 1.195 m: face 0.385 m above
  # the isocenter at q = 0. The lift column carries the housing along the source-detector axis;
  # at the nominal SID it lies inside the detector mount, at lower SIDs it closes the gap between
  # the housing and the mount.
  - name: detector
    after_joint: 3
    hulls:
      - name: housing
        box: {size: [0.50, 0.50, 0.15], chamfer: 0.03}
        position: [0.0, 0.0, 0.46]
      - name: lift
        box: {size: [0.12, 0.18, 0.30], chamfer: 0.01}
        position: [-0.02, 0.0, 0.685]
  # X-ray tube under the table: a 0.30 m diameter, 0.40 m long housing around the focal spot
  # (0.81 m below the isocenter) and the collimator box on top of it.
  - name: tube
    after_joint: 3
    hulls:
      - name: housing
        cylinder: {radius: 0.15, length: 0.40, sides: 16}
        position: [0.0, 0.0, -0.83]
        rpy: [1.5707963267948966, 0.0, 0.0]
      - name: collimator
        box: {size: [0.26, 0.26, 0.12], chamfer: 0.01}
        position: [0.0, 0.0, -0.62]
