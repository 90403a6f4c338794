# resolved copy of results/safety/oos_paper_stress/scene_files/195d29bfa673018c-seed202/stress_011.yaml (sha256 ac3bd6d4ea67894906e8c0934fe1de7fd88b5a7007d67e3ba43751e004d023af), kept with the run
name: stress_011
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6906229825890868
  - -0.047010226364206965
  - -0.0041864901647490705
  rpy:
  - -0.03505119615877639
  - -0.006389339790435277
  - -0.01735413915419444
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0855517737175535
  - 0.0
  - -0.4057131254499812
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.31073077244668823
    - 0.36696070983007567
    - 0.04153643521495536
    chamfer: 0.0
  position:
  - 0.03203555421379162
  - -0.06321855941800408
  - 0.05225076127525615
  rpy:
  - 0.0
  - 0.0
  - 0.008087351958191435
start_q:
- -0.06256440553931412
- 0.07042381563150121
- 0.012819982667540739
