# resolved copy of $TMPDIR/igtbench-scenes/306ca1c036f58406-seed304/clinical_001.yaml (sha256 54d8389fd93ed73f78bbebcb3050c98fc057793977baef1595030f63f42fe8b5), kept with the run
name: clinical_001
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7363664037916924
  - -0.009463215024081102
  - -0.2477485290446168
  rpy:
  - -0.0040018605282746735
  - 0.009464278574460807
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
    radius: 0.10108512250505734
    radius_y: 0.183791131827377
    length: 0.6432689613958195
    sides: 16
  position:
  - -0.06844207272344945
  - -0.03489775482820461
  - -0.07180714592569268
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.0902394727661715
    radius_y: 0.07219157821293719
    length: 0.19852684008557728
    sides: 16
  position:
  - 0.5181408907058138
  - -0.04511401627303693
  - -0.07871829626718063
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.07877449369636859
    radius_y: 0.17724261081682932
    length: 0.787744936963686
    sides: 16
  position:
  - -0.6972426896601784
  - -0.004373329464749706
  - -0.12431465716095448
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.2795897193260223
    - 0.12352208836720882
    - 0.07560261292672338
    chamfer: 0.0
  position:
  - 0.07545325282796328
  - 0.12364482299292945
  - -0.08321859557491482
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- 0.014457900820081943
- 0.05132974093588258
- 0.03216937345680154
