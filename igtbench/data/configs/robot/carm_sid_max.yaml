# The C-arm of carm.yaml with the detector raised to its largest source-image distance (face
# 0.385 m above the isocenter): the robot of the table-only scene (configs/scenario/table.yaml),
# where nothing with a large flat face comes near an obstacle.
extends: carm.yaml
name: azurion_like_carm_sid_max
source_image_distance:
  link: detector
  axis: [0.0, 0.0, 1.0]
  nominal_m: 1.195
  range_m: [0.89, 1.195]
  value_m: 1.195
