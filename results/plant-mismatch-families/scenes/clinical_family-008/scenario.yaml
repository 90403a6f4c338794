# resolved copy of $TMPDIR/igtbench-scenes/306ca1c036f58406-seed305/clinical_008.yaml (sha256 25588fa917dd8717034969a1c5e9ca4f75b35296363993264d626b96299912c5), kept with the run
name: clinical_008
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6535399310220587
  - -0.009253826192211878
  - -0.21098663384511307
  rpy:
  - 0.011111715299815039
  - 0.003600025767548221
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
    radius: 0.09480627140186053
    radius_y: 0.1723750389124737
    length: 0.6033126361936578
    sides: 16
  position:
  - 0.028142287544457717
  - -0.009981680252774926
  - -0.07626261873051206
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.10958951139820872
    radius_y: 0.08767160911856697
    length: 0.24109692507605918
    sides: 16
  position:
  - 0.5769416434316433
  - 0.03836657833282982
  - -0.098934516130601
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.08548012389435793
    radius_y: 0.19233027876230532
    length: 0.8548012389435793
    sides: 16
  position:
  - -0.7000813839015041
  - -0.004333640945090436
  - -0.11641877541343923
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
start_q:
- -0.047980749692933575
- 0.08432742702055973
- 0.03419148962206359
