# The paper's conditions for the Franka Panda (configs/robot/panda.yaml): a large flat face
# close under the tool and a second obstacle beside its path. The arm starts at its home (the
# "ready" pose, gripper down, the tool point 0.487 m above the floor); a table top 0.135 m
# under the fingertips spans the workspace in front of the arm, and the side board of a shelf
# stands 0.19 m to the arm's left. Both are outside every margin the experiments test (up to
# 0.12 m) at the start, and a tool-velocity movement meets the table or the board within a few
# centimetres of travel. The robot's base (panda_link0) is its static base, not an obstacle.
name: panda_bench
obstacles:
  - name: table_top
    box: {size: [0.6, 1.0, 0.04]}
    position: [0.55, 0.0, 0.322]
  - name: shelf_side
    box: {size: [0.6, 0.03, 0.55]}
    position: [0.55, 0.335, 0.63]
