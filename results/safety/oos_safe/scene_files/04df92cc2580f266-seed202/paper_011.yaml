# Scene 11 of the family 'paper' drawn with seed 202: start 0.130 m from the nearest obstacle (detector/housing - table_top).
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
