# resolved copy of $TMPDIR/igtbench-scenes/306ca1c036f58406-seed304/clinical_000.yaml (sha256 941ba96bdd5a30c432cac9d3542e6a74bb8b44da6260427098d44546fabf65f1), kept with the run
name: clinical_000
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6765014757401624
  - 0.021048467268612404
  - -0.22312395245382247
  rpy:
  - 0.013181633321748352
  - 0.008203688565387923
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
    radius: 0.12282833261818275
    radius_y: 0.22332424112396865
    length: 0.7816348439338903
    sides: 16
  position:
  - 0.06918399473446024
  - -0.016428277223357428
  - -0.05144570091934487
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09612110173037403
    radius_y: 0.07689688138429922
    length: 0.21146642380682285
    sides: 16
  position:
  - 0.5672422960919268
  - 0.036468248521921376
  - -0.07255841039621888
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.07758713286020492
    radius_y: 0.17457104893546108
    length: 0.7758713286020493
    sides: 16
  position:
  - -0.7341532972330769
  - 0.025482006415860167
  - -0.10667366168665565
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.3369515239917642
    - 0.2366903494353463
    - 0.06399150961564404
    chamfer: 0.0
  position:
  - -0.0770535235432529
  - -0.12782846662223593
  - -0.01885086668908359
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- 0.09176374262046383
- 0.017028323145428972
- -0.08212067823821963
