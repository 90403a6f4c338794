# Scene 5 of the family 'paper' drawn with seed 202: start 0.133 m from the nearest obstacle (detector/housing - table_top).
name: paper_005
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6991024518180444
  - 0.04147409287990615
  - -0.02002492549472945
  rpy:
  - -0.000461962878716457
  - -0.004193306103249135
  - -0.024354795968925837
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0906961182768216
  - 0.0
  - -0.428858545364833
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- 0.1211422812090315
- -0.03253885131682066
- -0.09911557361480308
