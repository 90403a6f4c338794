# resolved copy of $TMPDIR/igtbench-scenes/306ca1c036f58406-seed304/clinical_004.yaml (sha256 3e2d7f78a0c15793ebaa212868d36fa0e9b79ddfc8de1594eeecc55eee2bc5d9), kept with the run
name: clinical_004
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6914269132806424
  - -0.002558900001978587
  - -0.23765533779016706
  rpy:
  - 0.01643096099342101
  - 0.003595317693474683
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
    radius: 0.1127669118727043
    radius_y: 0.20503074885946238
    length: 0.7176076210081181
    sides: 16
  position:
  - -0.017840770039006124
  - -0.009348323469411932
  - -0.05138297531970642
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09325333663123421
    radius_y: 0.07460266930498737
    length: 0.20515734058871526
    sides: 16
  position:
  - 0.4874270189427692
  - 0.014261806620829653
  - -0.100088669498422
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.06890726173709098
    radius_y: 0.1550413389084547
    length: 0.6890726173709099
    sides: 16
  position:
  - -0.7764434930351518
  - 0.02147576103503397
  - -0.08061433043351646
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.31509936336443956
    - 0.24535127915836089
    - 0.06584157949742933
    chamfer: 0.0
  position:
  - -0.1542008738869984
  - 0.16476866604235846
  - -0.03069063700889879
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- 0.14823353490439303
- -0.0733612603565679
- 0.04795520453709137
