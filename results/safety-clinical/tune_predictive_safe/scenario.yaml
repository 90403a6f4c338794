# resolved copy of configs/scenario/clinical.yaml (sha256 9fd599ff7dc690112afe6f9a19eb5ebd2577cdedd7ef0c8bd118cdceae7a5fce), kept with the run
name: clinical
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
  colour: '#9a9a9a'
  position:
  - -0.7
  - 0.0
  - -0.23
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
  colour: '#9a9a9a'
  position:
  - -1.05
  - 0.0
  - -0.65
- name: torso
  cylinder:
    radius: 0.11
    radius_y: 0.2
    length: 0.7
    sides: 16
  colour: '#d6b296'
  position:
  - 0.0
  - 0.0
  - -0.09
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
- name: head
  cylinder:
    radius: 0.1
    radius_y: 0.08
    length: 0.22
    sides: 16
  colour: '#d6b296'
  position:
  - 0.51
  - 0.0
  - -0.1
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
- name: legs
  cylinder:
    radius: 0.08
    radius_y: 0.18
    length: 0.8
    sides: 16
  colour: '#d6b296'
  position:
  - -0.75
  - 0.0
  - -0.12
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
start_q:
- 0.0
- 0.0
- 0.0
