# Paper-like scenes (igtbench scenes --family experiments/families/paper.yaml): the paper scene's
# table close under the detector, moved, tilted and draped. Ranges are uniform; every scene
# starts at least start_clearance_m from every obstacle (above the factorial's 25 mm margin and
# the tuned margins of Table II; each stage still checks its own controllers' margins).
name: paper
base: ../../configs/scenario/paper.yaml
robot: ../../configs/robot/carm.yaml
start_clearance_m: 0.05
obstacles:
  table_top:
    position_m: [[-0.05, 0.05], [-0.05, 0.05], [-0.02, 0.03]]   # up to 3 cm higher than the paper's
    rpy_rad: [[-0.03, 0.03], [-0.01, 0.01], [-0.05, 0.05]]       # roll +-7.5 mm at its edges, pitch +-1.4 cm at its end
  pedestal:
    position_m: [[-0.05, 0.05], [0.0, 0.0], [-0.02, 0.03]]
extra_boxes:                                                    # drapes and equipment on the table, under the detector
  name: drape
  count: [0, 2]
  size_m: [[0.15, 0.50], [0.15, 0.45], [0.02, 0.08]]
  position_m: [[-0.50, 0.35], [-0.25, 0.25], [0.04, 0.08]]
  rpy_rad: [[0.0, 0.0], [0.0, 0.0], [-0.5, 0.5]]
start_q_rad: [[-0.15, 0.15], [-0.10, 0.10], [-0.10, 0.10]]
