# Scene 13 of the family 'clinical' drawn with seed 202: start 0.141 m from the nearest obstacle (detector/housing - torso).
name: clinical_013
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7223900526061507
  - -0.0015441640564424555
  - -0.20758742190209095
  rpy:
  - 0.006332824904972157
  - 0.006767474328832712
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
    radius: 0.11880955864465666
    radius_y: 0.2160173793539212
    length: 0.7560608277387242
    sides: 16
  position:
  - 0.00895448206897309
  - 0.0349961527197635
  - -0.09845758963449662
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.10945532379318404
    radius_y: 0.08756425903454723
    length: 0.2408017123450049
    sides: 16
  position:
  - 0.4130427461750537
  - -0.023933928640206492
  - -0.09448695752208178
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.07416262285167281
    radius_y: 0.1668659014162638
    length: 0.7416262285167281
    sides: 16
  position:
  - -0.7611729866849865
  - 0.019012454123909645
  - -0.12618754839020635
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.15575595055232733
    - 0.2341687040738534
    - 0.049988853652795526
    chamfer: 0.0
  position:
  - -0.10133433519523866
  - -0.02018605790047845
  - -0.029667198749245935
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- -0.0036591911861884596
- 0.09158657839982762
- 0.06379637072713293
