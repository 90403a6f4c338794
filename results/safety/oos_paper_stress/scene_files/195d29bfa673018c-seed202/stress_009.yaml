# Scene 9 of the family 'stress' drawn with seed 202: start 0.060 m from the nearest obstacle (detector/housing - drape_0).
name: stress_009
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6867851544009993
  - 0.0031330754942646907
  - 0.03594352352520617
  rpy:
  - -0.027574564714077154
  - 0.01963703065714982
  - 0.025153443374607787
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.023232342102378
  - 0.0
  - -0.4238957463863587
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.3447995115790294
    - 0.2959866732508206
    - 0.05757871980710101
    chamfer: 0.0
  position:
  - 0.29786193650874737
  - -0.200175431158158
  - 0.08691267348606041
  rpy:
  - 0.0
  - 0.0
  - -0.18721864444734415
start_q:
- -0.08225543818384451
- -0.06299124911303151
- 0.0018276899364672028
