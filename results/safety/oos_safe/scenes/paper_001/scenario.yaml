# resolved copy of results/safety/oos_safe/scene_files/04df92cc2580f266-seed202/paper_001.yaml (sha256 d26fce78bfb0c040c7a49c437182efc3e35b80cf7430bf3deed7eaef1c12701d), kept with the run
name: paper_001
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6605636073088821
  - 0.03991979734810393
  - -0.028994939508724102
  rpy:
  - 0.024003216651518076
  - -0.005636042798455376
  - 0.011784176991690196
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0391785591856997
  - 0.0
  - -0.4063182337604356
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.48610959641754914
    - 0.4122507834152347
    - 0.0379358353082374
    chamfer: 0.0
  position:
  - -0.49298574137447176
  - 0.11522886725110582
  - 0.0764968088225846
  rpy:
  - 0.0
  - 0.0
  - 0.40830586605530184
start_q:
- -0.016586704916521477
- -0.07608532085924058
- -0.05413116139792236
