# Clinical scenes (igtbench scenes --family experiments/families/clinical.yaml): the clinical
# scene's patient on the table, of other sizes and lying elsewhere, the table higher or lower,
# drapes beside the patient. Ranges are uniform; every scene starts at least start_clearance_m
# from every obstacle.
name: clinical
base: ../../configs/scenario/clinical.yaml
robot: ../../configs/robot/carm.yaml
start_clearance_m: 0.05
obstacles:
  table_top: {position_m: [[-0.05, 0.05], [-0.03, 0.03], [-0.02, 0.04]], rpy_rad: [[-0.02, 0.02], [-0.01, 0.01], [0.0, 0.0]]}
  torso: {position_m: [[-0.10, 0.10], [-0.05, 0.05], [-0.01, 0.04]], scale: [0.85, 1.15]}
  head: {position_m: [[-0.10, 0.10], [-0.05, 0.05], [-0.01, 0.04]], scale: [0.9, 1.1]}
  legs: {position_m: [[-0.10, 0.10], [-0.05, 0.05], [-0.01, 0.04]], scale: [0.85, 1.15]}
extra_boxes:
  name: drape
  count: [0, 2]
  size_m: [[0.15, 0.40], [0.10, 0.30], [0.03, 0.10]]
  position_m: [[-0.40, 0.40], [-0.30, 0.30], [-0.12, 0.0]]
start_q_rad: [[-0.15, 0.15], [-0.10, 0.10], [-0.10, 0.10]]
