# resolved copy of results/safety/oos_paper_stress/scene_files/195d29bfa673018c-seed202/stress_014.yaml (sha256 8d45c9f92e1e104cd3f674ba0ce254e5258fcdfa9de3eb86b52fe38d248fff30), kept with the run
name: stress_014
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7458499987297718
  - -0.023011559147281414
  - 0.02005787907837532
  rpy:
  - 0.00879649974440981
  - -0.01064458038973494
  - 0.05317047376817119
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.019007097968118
  - 0.0
  - -0.3772033364087362
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.41173671052882177
    - 0.3216610080999877
    - 0.05458634671936982
    chamfer: 0.0
  position:
  - -0.3435515180726239
  - 0.22313011142976313
  - 0.06671744743215319
  rpy:
  - 0.0
  - 0.0
  - -0.19464593421574172
start_q:
- 0.0618095830886089
- -0.013856128602713721
- -0.09895125319600429
