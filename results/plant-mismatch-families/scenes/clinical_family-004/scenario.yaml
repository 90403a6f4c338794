# resolved copy of $TMPDIR/igtbench-scenes/306ca1c036f58406-seed305/clinical_004.yaml (sha256 09b723c16d07aacc83c4266baa9cec89cbc503eb0be4ac18d3f154f4077dcea0), kept with the run
name: clinical_004
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6961955668103745
  - 0.008453373885094116
  - -0.21241377999370734
  rpy:
  - -0.0009591561502495932
  - 0.006407297073225583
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
    radius: 0.10145114034465147
    radius_y: 0.1844566188084572
    length: 0.6455981658296002
    sides: 16
  position:
  - -0.014338888437278
  - -0.03658768073839233
  - -0.05534820966755362
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09941472355557063
    radius_y: 0.07953177884445649
    length: 0.21871239182225535
    sides: 16
  position:
  - 0.44118983477009227
  - -0.0026137702586326653
  - -0.0909976606714316
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.07147383408332539
    radius_y: 0.1608161266874821
    length: 0.7147383408332538
    sides: 16
  position:
  - -0.8039523165034853
  - 0.04620520730717466
  - -0.12470917276562925
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
start_q:
- 0.06973669480730443
- 0.07021008816834406
- 0.02548580164083425
