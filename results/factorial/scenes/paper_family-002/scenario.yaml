# resolved copy of $TMPDIR/igtbench-scenes/04df92cc2580f266-seed303/paper_002.yaml (sha256 8d131df3e02023c24a27ebb47c2c8b0aaa2bdc94b78a88364db007d75a6c2ef6), kept with the run
name: paper_002
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7417648224302317
  - 0.01769509152828827
  - 0.0041354368531712395
  rpy:
  - 0.004161568030823459
  - 0.007467692221897465
  - -0.011155899336230457
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.017707027542111
  - 0.0
  - -0.41461635047085305
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.19040877925217137
    - 0.429222393953933
    - 0.04816634103683318
    chamfer: 0.0
  position:
  - 0.20819845104861445
  - 0.05260978416524964
  - 0.05559633503344852
  rpy:
  - 0.0
  - 0.0
  - 0.17683517190306675
start_q:
- 0.03264190239270648
- 0.0629900201129987
- -0.04426838459033429
