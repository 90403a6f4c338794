# Scene 14 of the family 'clinical' drawn with seed 202: start 0.103 m from the nearest obstacle (detector/housing - torso).
name: clinical_014
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7458499987297718
  - -0.013806935488368848
  - -0.21994212092162468
  rpy:
  - 0.0029321665814699346
  - -0.0035481934632449795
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
    radius: 0.10268270373551353
    radius_y: 0.18669582497366097
    length: 0.6534353874078133
    sides: 16
  position:
  - 0.061985804063764166
  - 0.011479654140440353
  - -0.056002780340613505
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09019841482853465
    radius_y: 0.07215873186282772
    length: 0.19843651262277623
    sides: 16
  position:
  - 0.5595638345878982
  - 0.007220336033329236
  - -0.09784471106719182
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.0779281148826519
    radius_y: 0.17533825848596676
    length: 0.779281148826519
    sides: 16
  position:
  - -0.6607479554280947
  - -0.01656510513569364
  - -0.09178799083187503
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
start_q:
- 0.0618095830886089
- -0.013856128602713721
- -0.09895125319600429
