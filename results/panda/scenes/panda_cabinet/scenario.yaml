# resolved copy of configs/scenario/panda_cabinet.yaml (sha256 b7887567544e1f0fc446f43f39009b3f1a48fdd02426739afada08e0bd8637a3), kept with the run
name: panda_cabinet
obstacles:
- name: table_top
  box:
    size:
    - 0.6
    - 1.0
    - 0.04
  position:
  - 0.55
  - 0.0
  - 0.322
- name: side_left
  box:
    size:
    - 0.18
    - 0.03
    - 0.568
  position:
  - 0.39
  - 0.25
  - 0.626
- name: side_right
  box:
    size:
    - 0.18
    - 0.03
    - 0.568
  position:
  - 0.39
  - -0.25
  - 0.626
- name: back
  box:
    size:
    - 0.03
    - 0.53
    - 0.568
  position:
  - 0.495
  - 0.0
  - 0.626
- name: top
  box:
    size:
    - 0.18
    - 0.53
    - 0.03
  position:
  - 0.39
  - 0.0
  - 0.925
