# Scene 6 of the family 'paper' drawn with seed 202: start 0.069 m from the nearest obstacle (detector/housing - drape_0).
name: paper_006
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7098747622920659
  - -0.026758664547606083
  - 0.002831571988685012
  rpy:
  - 0.010365957275010038
  - -0.005776762739857977
  - -0.04509121953553531
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0034950266571572
  - 0.0
  - -0.42637601418877175
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.48709054395673423
    - 0.4153283881124369
    - 0.04264598956997594
    chamfer: 0.0
  position:
  - 0.1546870550636209
  - -0.11832815011704079
  - 0.0558770135215327
  rpy:
  - 0.0
  - 0.0
  - -0.3058971168021446
start_q:
- -0.05031258656065797
- 0.09460821432714364
- -0.060902497537804856
