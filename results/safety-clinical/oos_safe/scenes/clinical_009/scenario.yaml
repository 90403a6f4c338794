# resolved copy of results/safety-clinical/oos_safe/scene_files/306ca1c036f58406-seed202/clinical_009.yaml (sha256 1314c8a364be97b0f522bfd0a83ec9ed2d0c377a76721c7576242083cec5739b), kept with the run
name: clinical_009
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7417465190106568
  - -0.016311584793586735
  - -0.24754181167065578
  rpy:
  - 0.0031330734046745162
  - 0.007954507165239268
  - 0.0
  colour: '#9a9a9a'
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.05
  - 0.0
  - -0.65
  rpy:
  - 0.0
  - 0.0
  - 0.0
  colour: '#9a9a9a'
- name: torso
  cylinder:
    radius: 0.09744851288098642
    radius_y: 0.17717911432906625
    length: 0.6201269001517318
    sides: 16
  position:
  - -0.044197991678811714
  - -0.015139660225136409
  - -0.07678075594034736
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09752244294717309
    radius_y: 0.07801795435773846
    length: 0.21454937448378078
    sides: 16
  position:
  - 0.5097720248199177
  - 0.038149987280777925
  - -0.10129366879504431
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.08337520265056188
    radius_y: 0.18759420596376422
    length: 0.8337520265056189
    sides: 16
  position:
  - -0.7814777164371773
  - -0.03957190955849014
  - -0.10172187151180764
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
start_q:
- 0.041165501113204356
- -0.06964283635793417
- 0.02064503711613533
