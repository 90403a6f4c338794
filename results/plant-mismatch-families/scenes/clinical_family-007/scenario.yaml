# resolved copy of $TMPDIR/igtbench-scenes/306ca1c036f58406-seed305/clinical_007.yaml (sha256 d118f3a2a889a52ac1e404266f110c17b4bed50c7fc880750a9ede13daf3575e), kept with the run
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
  - -0.7441570422854047
  - 0.02791214763809733
  - -0.2086073958516617
  rpy:
  - 0.010588306964299448
  - 0.0014354317028068223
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
    radius: 0.09745637129096614
    radius_y: 0.17719340234721118
    length: 0.6201769082152391
    sides: 16
  position:
  - 0.00033686228806668883
  - 0.03814518713460288
  - -0.06307105069711222
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.0926455038055518
    radius_y: 0.07411640304444143
    length: 0.20382010837221393
    sides: 16
  position:
  - 0.5065208302547412
  - 0.03020563736090144
  - -0.09607914854061482
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.07605278142028002
    radius_y: 0.17111875819563005
    length: 0.7605278142028002
    sides: 16
  position:
  - -0.7996867974253464
  - 0.009308094812308244
  - -0.09689548188470071
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
start_q:
- -0.1312900936822495
- -0.03579532980255984
- 0.07790002374628585
