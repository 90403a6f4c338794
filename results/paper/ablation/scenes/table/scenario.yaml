# resolved copy of configs/scenario/table.yaml (sha256 bb5e27f0a4783476705f32b760ee6cbc62f6b0be5b9ef03703175f8bd6d0aaf8), kept with the run
name: table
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
  - -0.23
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
  position:
  - -1.05
  - 0.0
  - -0.65
start_q:
- 0.0
- 0.0
- 0.0
