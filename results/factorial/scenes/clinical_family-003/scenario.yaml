# resolved copy of $TMPDIR/igtbench-scenes/306ca1c036f58406-seed304/clinical_003.yaml (sha256 92d74121ff38fdddaef73685d96956b2a03871f34b144a7af3df1880cbeb972e), kept with the run
name: clinical_003
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6998924401071062
  - 0.0030387929176585726
  - -0.24448289564392922
  rpy:
  - 0.007874439512555696
  - 0.006892679542890518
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
    radius: 0.12546444941408283
    radius_y: 0.22811718075287787
    length: 0.7984101326350724
    sides: 16
  position:
  - 0.04186193066845731
  - 0.028390595673108462
  - -0.08139545622443327
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09627135864427244
    radius_y: 0.07701708691541796
    length: 0.21179698901739938
    sides: 16
  position:
  - 0.42703284319536566
  - -0.028194900859986438
  - -0.08258049971480497
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.0831145132232124
    radius_y: 0.1870076547522279
    length: 0.831145132232124
    sides: 16
  position:
  - -0.7277523822963645
  - 0.00579600548390017
  - -0.08041058017473139
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
start_q:
- 0.08663906444784122
- 0.0953108625991152
- -0.024757478413792305
