# Scene 11 of the family 'clinical' drawn with seed 202: start 0.109 m from the nearest obstacle (detector/housing - torso).
name: clinical_011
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
  - -0.004006965198358123
  - -0.21633513743004468
  rpy:
  - 0.0058253780529974805
  - -0.004420798555110721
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
    radius: 0.12465443593862165
    radius_y: 0.2266444289793121
    length: 0.7932555014275923
    sides: 16
  position:
  - -0.08859579178553896
  - 0.02541536468574203
  - -0.06008155278449496
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09917519437575208
    radius_y: 0.07934015550060167
    length: 0.21818542762665458
    sides: 16
  position:
  - 0.4924969328317408
  - -0.0133611330200114
  - -0.09261265280263824
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.08977513629760235
    radius_y: 0.2019940566696053
    length: 0.8977513629760235
    sides: 16
  position:
  - -0.7751955349612449
  - 0.043136397533496046
  - -0.10083766892753057
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
start_q:
- 0.0831633097812399
- 0.05458316628593715
- -0.008609177322095096
