# resolved copy of $TMPDIR/igtbench-scenes/306ca1c036f58406-seed304/clinical_002.yaml (sha256 c895a8a8d6b9f7b449669ea6ac24b8c38445f0bbe362aa7fc62ca9d78a1fa214), kept with the run
name: clinical_002
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7465874233122834
  - -0.01162702720015622
  - -0.23367736328851224
  rpy:
  - 0.011772053393330383
  - -0.008075651131900223
  - 0.0
  colour: '#9a9a9a'
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.05
  - 0.0
  - -0.65
  rpy:
  - 0.0
  - 0.0
  - 0.0
  colour: '#9a9a9a'
- name: torso
  cylinder:
    radius: 0.10413194895014885
    radius_y: 0.18933081627299791
    length: 0.6626578569554926
    sides: 16
  position:
  - -0.0753810880064588
  - 0.012126429069028402
  - -0.06739993391421903
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09763043394045949
    radius_y: 0.07810434715236758
    length: 0.21478695466901085
    sides: 16
  position:
  - 0.5693305561185363
  - -0.02628173100049158
  - -0.10495872010996869
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.09111417102660503
    radius_y: 0.20500688480986132
    length: 0.9111417102660504
    sides: 16
  position:
  - -0.6601733625702441
  - -0.04111266921422649
  - -0.11918428363250425
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
start_q:
- -0.10135422370479384
- -0.018156733745430392
- -0.06545226435619436
