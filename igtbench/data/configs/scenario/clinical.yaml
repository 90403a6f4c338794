# Clinical scene (the default): a patient lying supine on the operating table, head toward the
# C-arm, with the detector brought down to a clinical source-image distance (configs/robot/
# carm.yaml: SID 0.985 m, face 0.175 m above the isocenter, 0.153 m above the patient).
#
# Table as in table.yaml: top surface 0.20 m below the isocenter, its end 0.7 m past the
# isocenter inside the C-arc's throat, the pedestal further along -x.
#
# The patient is three convex bodies (elliptic prisms along x, so the detector slides over a
# rounded body, not a box edge), sized for an average adult from the ANSUR II anthropometric
# survey (Gordon et al., 2012 Anthropometric Survey of U.S. Army Personnel, NATICK/TR-15/007,
# 2014; means of about: chest depth 0.25 m, chest breadth 0.33 m, biacromial breadth 0.40 m,
# hip breadth 0.35 m, head breadth 0.155 m, head length 0.195 m, stature 1.75 m):
#   torso  0.22 m deep (the standing chest depth of about 0.25 m flattens when supine), 0.40 m
#          wide (between the chest and the shoulders), 0.70 m long (shoulders to hips), centred
#          on the isocenter along x, as for a cardiac or abdominal procedure; its top is 0.02 m
#          above the isocenter, so the isocenter sits at about half the body's depth, where the
#          heart is;
#   head   0.20 m deep, 0.16 m wide, 0.22 m long, on the table toward the C-arm;
#   legs   both legs as one body, 0.16 m deep, 0.36 m wide, 0.80 m long.
# A cylinder's `radius` is along its local x, which the pitch of pi/2 turns to world -z
# (vertical semi-axis); `radius_y` is lateral; the length runs along world x.
name: clinical
obstacles:
  - name: table_top
    box: {size: [2.8, 0.5, 0.06]}
    colour: '#9a9a9a'
    position: [-0.7, 0.0, -0.23]
  - name: pedestal
    box: {size: [0.50, 0.36, 0.78]}
    colour: '#9a9a9a'
    position: [-1.05, 0.0, -0.65]
  - name: torso
    cylinder: {radius: 0.11, radius_y: 0.20, length: 0.70, sides: 16}
    colour: '#d6b296'
    position: [0.0, 0.0, -0.09]
    rpy: [0.0, 1.5707963267948966, 0.0]
  - name: head
    cylinder: {radius: 0.10, radius_y: 0.08, length: 0.22, sides: 16}
    colour: '#d6b296'
    position: [0.51, 0.0, -0.10]
    rpy: [0.0, 1.5707963267948966, 0.0]
  - name: legs
    cylinder: {radius: 0.08, radius_y: 0.18, length: 0.80, sides: 16}
    colour: '#d6b296'
    position: [-0.75, 0.0, -0.12]
    rpy: [0.0, 1.5707963267948966, 0.0]
start_q: [0.0, 0.0, 0.0]
