# Harder paper-like scenes (igtbench scenes --family experiments/families/stress.yaml): the paper
# family's table raised further and tilted more, with one to three drapes or boxes always on it
# under the detector's path. Its ranges reach the held-out scene on which the tuned predictive
# controller was first seen to collide (a table tilted close under the detector and a drape box
# the detector went 2.8 cm into), which the paper and clinical families do not. Ranges are
# uniform; every scene starts at least start_clearance_m from every obstacle.
name: stress
base: ../../configs/scenario/paper.yaml
robot: ../../configs/robot/carm.yaml
start_clearance_m: 0.05
obstacles:
  table_top:
    position_m: [[-0.05, 0.05], [-0.05, 0.05], [0.0, 0.06]]     # 0-6 cm higher than the paper's
    rpy_rad: [[-0.06, 0.06], [-0.03, 0.03], [-0.10, 0.10]]       # roll +-1.5 cm at its edges, pitch +-4 cm at its end
  pedestal:
    position_m: [[-0.05, 0.05], [0.0, 0.0], [0.0, 0.06]]
extra_boxes:                                                    # drapes and equipment under the detector
  name: drape
  count: [1, 3]
  size_m: [[0.15, 0.50], [0.15, 0.45], [0.04, 0.10]]
  position_m: [[-0.35, 0.30], [-0.25, 0.25], [0.05, 0.10]]
  rpy_rad: [[0.0, 0.0], [0.0, 0.0], [-0.5, 0.5]]
start_q_rad: [[-0.15, 0.15], [-0.10, 0.10], [-0.10, 0.10]]
