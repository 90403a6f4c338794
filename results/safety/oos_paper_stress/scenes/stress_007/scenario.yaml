# resolved copy of results/safety/oos_paper_stress/scene_files/195d29bfa673018c-seed202/stress_007.yaml (sha256 7c52a8fa35bb549d633b827ce3d5c1ece8f2757dd6962c01b1609bad227fc190), kept with the run
name: stress_007
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6778162097373049
  - 0.027169963733599062
  - 0.015250977904248642
  rpy:
  - -0.03242522350016504
  - 0.025727892997328403
  - 0.025650721089283873
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0750512460632098
  - 0.0
  - -0.4228784664351464
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.3702578418716741
    - 0.21835425364698396
    - 0.07928166161158304
    chamfer: 0.0
  position:
  - -0.24951351403534466
  - -0.08742482867145457
  - 0.06722498087306
  rpy:
  - 0.0
  - 0.0
  - -0.2030592017858025
start_q:
- -0.05817550647320946
- -0.03442247979977596
- -0.055807455322704015
