# Scene 3 of the family 'clinical' drawn with seed 202: start 0.122 m from the nearest obstacle (detector/housing - torso).
name: clinical_003
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7006435576434211
  - -0.011102803633720154
  - -0.19598360401906922
  rpy:
  - -0.014385644289006162
  - -0.004773852697320378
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
    radius: 0.10965171597475512
    radius_y: 0.1993667563177366
    length: 0.697783647112078
    sides: 16
  position:
  - -0.015426555355716354
  - 0.03232497616897852
  - -0.06217547377031465
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09435783231342479
    radius_y: 0.07548626585073982
    length: 0.20758723108953453
    sides: 16
  position:
  - 0.5125189166476442
  - 0.0076207551616543495
  - -0.09105680359706846
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.08147682190568974
    radius_y: 0.1833228492878019
    length: 0.8147682190568974
    sides: 16
  position:
  - -0.708369867923824
  - 0.016800139834865307
  - -0.10847481118520935
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
start_q:
- 0.059002849257514645
- -0.06521253343034969
- -0.0019188267425070266
