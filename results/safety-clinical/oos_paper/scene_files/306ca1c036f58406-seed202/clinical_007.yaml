# Scene 7 of the family 'clinical' drawn with seed 202: start 0.123 m from the nearest obstacle (detector/housing - torso).
name: clinical_007
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7464333728904685
  - -0.01308242096568658
  - -0.22995578377871265
  rpy:
  - 0.012028559156595803
  - 0.008926925380421691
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
    radius: 0.12430606526935599
    radius_y: 0.22601102776246546
    length: 0.791038597168629
    sides: 16
  position:
  - 0.0027477927587554324
  - -0.00181293260432204
  - -0.09446009242542164
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.10930759025736769
    radius_y: 0.08744607220589416
    length: 0.24047669856620893
    sides: 16
  position:
  - 0.5024231617698971
  - -0.01141718663749862
  - -0.0694289807938813
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.09140422261566371
    radius_y: 0.20565950088524335
    length: 0.9140422261566372
    sides: 16
  position:
  - -0.8213349066252351
  - 0.033702108408940515
  - -0.09919784022301453
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.17093051467400952
    - 0.12949061887865093
    - 0.09762993444041426
    chamfer: 0.0
  position:
  - -0.19068885300018037
  - 0.06471229426498454
  - -0.1123335532432231
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- -0.010435648111871226
- 0.0608205892033398
- 0.08655422709251467
