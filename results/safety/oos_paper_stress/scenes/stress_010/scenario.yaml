# resolved copy of results/safety/oos_paper_stress/scene_files/195d29bfa673018c-seed202/stress_010.yaml (sha256 45de9c9b7baf7424327fd1298f87a6fc3956388f23a1dcf85cf166ea9a1f28ec), kept with the run
name: stress_010
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7293166832798286
  - -0.015362359620753732
  - 0.041323244260854756
  rpy:
  - 0.005128945088816617
  - 0.003660102720232934
  - -0.032528567443030384
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0153060003914576
  - 0.0
  - -0.37523584521275305
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.28503022287597823
    - 0.20112510895648572
    - 0.0869678278036044
    chamfer: 0.0
  position:
  - -0.18040032026503333
  - 0.17750032028699197
  - 0.06993760911327304
  rpy:
  - 0.0
  - 0.0
  - -0.2236941237488893
start_q:
- -0.10174751434403792
- -0.04738569520837508
- 0.07669116238159285
