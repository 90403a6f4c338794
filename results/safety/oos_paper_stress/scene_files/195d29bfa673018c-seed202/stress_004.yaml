# Scene 4 of the family 'stress' drawn with seed 202: start 0.062 m from the nearest obstacle (detector/housing - drape_0).
name: stress_004
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.700711675656566
  - 0.019885278480553062
  - 0.004830541138115756
  rpy:
  - 0.011365487608497121
  - -0.02888629457060433
  - -0.06411149879810382
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0066419567809155
  - 0.0
  - -0.38543246238991524
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.1620717223205324
    - 0.2015317495852182
    - 0.06041044999774302
    chamfer: 0.0
  position:
  - -0.28454761007015456
  - 0.20259763353583776
  - 0.05672688455741628
  rpy:
  - 0.0
  - 0.0
  - 0.4984637368917265
start_q:
- 0.04195085183545608
- -0.09162507765538917
- -0.024712576065451186
