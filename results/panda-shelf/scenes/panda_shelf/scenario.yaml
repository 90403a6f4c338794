# resolved copy of configs/scenario/panda_shelf.yaml (sha256 b3de9cc5eeb84c339ce36afee952f6d7eb9a0acf8e83fab5d3dffe5a71fc0d98), kept with the run
name: panda_shelf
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
- name: shelf_left
  box:
    size:
    - 0.6
    - 0.03
    - 0.55
  position:
  - 0.55
  - 0.335
  - 0.63
- name: shelf_right
  box:
    size:
    - 0.6
    - 0.03
    - 0.55
  position:
  - 0.55
  - -0.335
  - 0.63
- name: shelf_back
  box:
    size:
    - 0.03
    - 0.7
    - 0.55
  position:
  - 0.75
  - 0.0
  - 0.63
