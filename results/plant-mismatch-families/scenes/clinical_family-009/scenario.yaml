# resolved copy of $TMPDIR/igtbench-scenes/306ca1c036f58406-seed305/clinical_009.yaml (sha256 f3a983eefb5d5500f317116233a5e338f9cba156cdb2c94eea1d30cedf38a336), kept with the run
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
  - -0.6804540134038451
  - -0.007159697401632893
  - -0.24810468077901393
  rpy:
  - -0.0037790137294657425
  - 0.008890569407528472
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
    radius: 0.10025647276803921
    radius_y: 0.1822844959418895
    length: 0.6379957357966132
    sides: 16
  position:
  - 0.03132561639127768
  - 0.008094139627067308
  - -0.05266798968536088
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09145263839016995
    radius_y: 0.07316211071213596
    length: 0.2011958044583739
    sides: 16
  position:
  - 0.5713699562990575
  - -0.01043960323226932
  - -0.10104524331528475
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.0687199143340421
    radius_y: 0.15461980725159474
    length: 0.6871991433404211
    sides: 16
  position:
  - -0.8448099411690312
  - 0.04928463167910119
  - -0.08516139162688594
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.36682581128212977
    - 0.27085915120517257
    - 0.045658356570018495
    chamfer: 0.0
  position:
  - 0.0004640974873303394
  - -0.036924823406968676
  - -0.04720754718853368
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- -0.03317760015564607
- -0.06948055322066848
- 6.361176970577642e-05
