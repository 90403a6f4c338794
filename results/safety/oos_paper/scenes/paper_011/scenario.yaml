# resolved copy of results/safety/oos_paper/scene_files/04df92cc2580f266-seed202/paper_011.yaml (sha256 455a70ec3c904766b51cafcb1041e21670606b0add5b3493ec2e79f6bda3c685), kept with the run
name: paper_011
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6698208349986015
  - -0.006678275330596874
  - -0.0019459478583705603
  rpy:
  - 0.008738067079496224
  - -0.004420798555110721
  - 0.003192350157844713
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0942978958927696
  - 0.0
  - -0.41008155278449493
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- -0.026254600752388807
- -0.0267222660400228
- -0.030450611210552925
