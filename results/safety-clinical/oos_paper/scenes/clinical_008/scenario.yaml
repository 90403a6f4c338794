# resolved copy of results/safety-clinical/oos_paper/scene_files/306ca1c036f58406-seed202/clinical_008.yaml (sha256 6dadb8c02fe0fefe3523a045b3e19f63254cde230cd97ec62e06597cc3221549), kept with the run
name: clinical_008
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6988674781880075
  - -0.009353477759733338
  - -0.205838055973739
  rpy:
  - -0.0029130616986318934
  - 0.0016898440972082825
  - 0.0
  colour: '#9a9a9a'
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.05
  - 0.0
  - -0.65
  rpy:
  - 0.0
  - 0.0
  - 0.0
  colour: '#9a9a9a'
- name: torso
  cylinder:
    radius: 0.1141125347394892
    radius_y: 0.20747733588998038
    length: 0.7261706756149312
    sides: 16
  position:
  - -0.020911057948670625
  - 0.04456070941944401
  - -0.05619160072809485
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09827960043265367
    radius_y: 0.07862368034612294
    length: 0.21621512095183806
    sides: 16
  position:
  - 0.47187292357501587
  - 0.026532494214082297
  - -0.08422741312783641
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.07823137257890544
    radius_y: 0.17602058830253725
    length: 0.7823137257890544
    sides: 16
  position:
  - -0.8484421720499999
  - 0.04748327546582215
  - -0.10267797798441305
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.3627088366772485
    - 0.22090710514650125
    - 0.08257391004595853
    chamfer: 0.0
  position:
  - -0.25463468360378283
  - -0.15979827959600337
  - -0.0962460945018188
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- 0.14021766363264207
- -0.07741838154609443
- -0.023833104409847455
