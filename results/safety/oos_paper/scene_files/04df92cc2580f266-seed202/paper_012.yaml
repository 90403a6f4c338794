# Scene 12 of the family 'paper' drawn with seed 202: start 0.075 m from the nearest obstacle (detector/housing - drape_0).
name: paper_012
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.693934220993798
  - 0.024378216972348113
  - -0.029287680275996646
  rpy:
  - 0.011796898780582495
  - -0.003980009546276486
  - -0.004008125013238453
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.026110547676963
  - 0.0
  - -0.4395408990574548
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.48466318337384395
    - 0.18446414316628035
    - 0.03897310489313696
    chamfer: 0.0
  position:
  - 0.1508629569053228
  - 0.13805857363989343
  - 0.07690867973736257
  rpy:
  - 0.0
  - 0.0
  - 0.21639630909874308
start_q:
- -0.033563391450661506
- 0.029315990797868896
- -0.0616686093365868
