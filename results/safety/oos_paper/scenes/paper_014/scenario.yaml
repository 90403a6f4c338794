# resolved copy of results/safety/oos_paper/scene_files/04df92cc2580f266-seed202/paper_014.yaml (sha256 aa72ede23ba63b54f300caa44848e85c5d03d4b3a90395400628f9da839f52e4), kept with the run
name: paper_014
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
  - -0.004951767434687232
  rpy:
  - 0.004398249872204905
  - -0.0035481934632449795
  - 0.026585236884085595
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
  - -0.4060027803406135
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- 0.07434575188184725
- 0.014440672066658472
- -0.051378844268767265
