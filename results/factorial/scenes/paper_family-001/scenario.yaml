# resolved copy of $TMPDIR/igtbench-scenes/04df92cc2580f266-seed303/paper_001.yaml (sha256 1500e64adffc38529ec7ede9059c21e466a522c98bb087aaa630d8e0c8b8b350), kept with the run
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
  - -0.7103454252660807
  - -0.03227099681103044
  - -0.017490265859071364
  rpy:
  - -0.006968337605497629
  - -0.002272089417717933
  - 0.011534742873456405
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.047583949144859
  - 0.0
  - -0.4122231245272006
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- -0.12461520491041896
- 0.03037086685031412
- -0.03596910985214799
