# The Franka Panda (configs/robot/panda.yaml) with its hand in a cabinet: the table top of
# panda_bench.yaml as the floor, two side boards, a back board and a top board, each face
# 0.12-0.135 m from the arm at home, open toward the robot. Nearly every tool-velocity command
# meets a face within a few seconds, and the hand's closest point switches from face to face as
# it slides along them: the paper's conditions on an arm (docs/robots.md, "calibration"). The
# start is the home pose, 0.121 m from the nearest face (link 5 to a side board), outside every
# margin the experiments test (up to 0.12 m). The Panda's factorial
# (experiments/factorial_panda.yaml) runs here.
name: panda_cabinet
obstacles:
  - name: table_top
    box: {size: [0.6, 1.0, 0.04]}
    position: [0.55, 0.0, 0.322]
  - name: side_left
    box: {size: [0.18, 0.03, 0.568]}
    position: [0.39, 0.25, 0.626]
  - name: side_right
    box: {size: [0.18, 0.03, 0.568]}
    position: [0.39, -0.25, 0.626]
  - name: back
    box: {size: [0.03, 0.53, 0.568]}
    position: [0.495, 0.0, 0.626]
  - name: top
    box: {size: [0.18, 0.53, 0.03]}
    position: [0.39, 0.0, 0.925]
