# resolved copy of results/safety/oos_paper_stress/scene_files/195d29bfa673018c-seed202/stress_005.yaml (sha256 3f39bbeee15aafdfc3003f60fa2327ddf25778664ef8bc5dbc12d1dc2ec73fb9), kept with the run
name: stress_005
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7446018663466831
  - -0.03935945286608329
  - 0.00527623241648815
  rpy:
  - 0.041981566526166275
  - -0.002066072075667707
  - -0.07806812509197375
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0910343062792083
  - 0.0
  - -0.41309215372913666
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.29253675200534957
    - 0.28686573425716455
    - 0.042950195722419995
    chamfer: 0.0
  position:
  - 0.015334216725458483
  - 0.052201217073419404
  - 0.06474226072017966
  rpy:
  - 0.0
  - 0.0
  - -0.09834300471371893
start_q:
- 0.07280459112054802
- 0.002450920491358352
- 0.038271605274849824
