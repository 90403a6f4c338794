# The Franka Panda (configs/robot/panda.yaml) working into a shelf: the table top of
# panda_bench.yaml as its floor, 0.135 m under the fingertips, two side boards 0.19 m from the
# hand and a back board 0.43 m ahead of the tool point, so that most directions of a
# tool-velocity command meet a large flat face within 0.4 m of travel. The arm starts at its
# home, outside every margin the experiments test (up to 0.12 m). The factorial of the point
# models on the arm (experiments/factorial_panda.yaml) runs here.
name: panda_shelf
obstacles:
  - name: table_top
    box: {size: [0.6, 1.0, 0.04]}
    position: [0.55, 0.0, 0.322]
  - name: shelf_left
    box: {size: [0.6, 0.03, 0.55]}
    position: [0.55, 0.335, 0.63]
  - name: shelf_right
    box: {size: [0.6, 0.03, 0.55]}
    position: [0.55, -0.335, 0.63]
  - name: shelf_back
    box: {size: [0.03, 0.7, 0.55]}
    position: [0.75, 0.0, 0.63]
