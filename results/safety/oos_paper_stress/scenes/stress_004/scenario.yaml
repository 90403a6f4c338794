# resolved copy of results/safety/oos_paper_stress/scene_files/195d29bfa673018c-seed202/stress_004.yaml (sha256 6374eef6a060a0b892184055bc90c10c004b4f7ad94be7e8da27458232a4ea0b), kept with the run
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
