# resolved copy of $TMPDIR/igtbench-scenes/306ca1c036f58406-seed305/clinical_002.yaml (sha256 10fc9eb6a932d061e87e6c925241525ab0010bba65bae0f947e6dde08df57b05), kept with the run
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
  - -0.7424809685029775
  - 0.020406323486801006
  - -0.23403602623677786
  rpy:
  - -0.009262620654918608
  - -0.0003828142217686143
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
    radius: 0.0981016186719832
    radius_y: 0.17836657940360584
    length: 0.6242830279126204
    sides: 16
  position:
  - 0.007382178168576781
  - -0.007247912170860661
  - -0.09923420939452786
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.0928462234436402
    radius_y: 0.07427697875491215
    length: 0.20426169157600843
    sides: 16
  position:
  - 0.4242307793766208
  - 0.013922623907684062
  - -0.07404985203678432
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.09134714546942516
    radius_y: 0.2055310773062066
    length: 0.9134714546942515
    sides: 16
  position:
  - -0.6707458462802641
  - 0.00036151840792070233
  - -0.09708545825715541
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.3117120188673388
    - 0.13710086223786797
    - 0.06743837730507413
    chamfer: 0.0
  position:
  - 0.09018197720900584
  - 0.1251541751061932
  - -0.07604160064857032
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- 0.09483402902071911
- 0.006388651337859777
- -0.04614459886272826
