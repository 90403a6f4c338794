# resolved copy of configs/scenario/paper.yaml (sha256 0af6d966f999384702fc829d79ac0db3bdfc002c42ba3f4bd987505f30406047), kept with the run
name: paper
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
  position:
  - -0.7
  - 0.0
  - -0.01
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
  position:
  - -1.05
  - 0.0
  - -0.43
start_q:
- 0.0
- 0.0
- 0.0
