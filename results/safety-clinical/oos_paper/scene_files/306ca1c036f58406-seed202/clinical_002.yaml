# Scene 2 of the family 'clinical' drawn with seed 202: start 0.140 m from the nearest obstacle (detector/housing - torso).
name: clinical_002
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7078934864042639
  - 0.002254539530767208
  - -0.20235895608209664
  rpy:
  - -0.011012432016830527
  - 0.004424073426094197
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
    radius: 0.11329255880150527
    radius_y: 0.2059864705481914
    length: 0.7209526469186698
    sides: 16
  position:
  - 0.051697459092506476
  - 0.03975769163810004
  - -0.09399021031942713
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.10603757638381923
    radius_y: 0.08483006110705539
    length: 0.2332826680444023
    sides: 16
  position:
  - 0.5525379905676884
  - 0.014412498388945913
  - -0.07956375911742378
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.07701843357702033
    radius_y: 0.17329147554829574
    length: 0.7701843357702034
    sides: 16
  position:
  - -0.8453586584498209
  - 0.021472781457652898
  - -0.08647641717796452
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.32249920046091607
    - 0.14302621702481888
    - 0.041657703571673955
    chamfer: 0.0
  position:
  - -0.34736464953069207
  - -0.10619389076073216
  - -0.03696121230295718
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- 0.13270245686800233
- -0.09261981238554254
- -0.030955611595289464
