# resolved copy of results/safety/oos_paper_stress/scene_files/195d29bfa673018c-seed202/stress_000.yaml (sha256 ed96f53564ad0d8a8b379276a28b14c6598f0a44a7004345f28a285dc75d310e), kept with the run
name: stress_000
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6932979055847913
  - -0.003186526124000888
  - 0.03048134785930707
  rpy:
  - 0.0017855546189369312
  - -0.01915084437213251
  - -0.07638389628269233
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0678116184126198
  - 0.0
  - -0.3746010213694278
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.2141614718635352
    - 0.43088032301679036
    - 0.09032530760486362
    chamfer: 0.0
  position:
  - 0.2860947449679596
  - -0.08536760168647045
  - 0.07115216872928228
  rpy:
  - 0.0
  - 0.0
  - -0.3304651052693178
start_q:
- 0.10388625517946751
- 0.054095511462016715
- -0.06131904438785625
