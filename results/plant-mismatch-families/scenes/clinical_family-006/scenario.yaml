# resolved copy of $TMPDIR/igtbench-scenes/306ca1c036f58406-seed305/clinical_006.yaml (sha256 9f92466cf8ab423c00ba2d93b48db589343c8c750003a4c42555191e7d87aab9), kept with the run
name: clinical_006
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6653236911842183
  - 0.007393286357435212
  - -0.2031816555426721
  rpy:
  - 0.0074265243034102695
  - -0.003349416631236595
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
    radius: 0.10807885976043506
    radius_y: 0.19650701774624557
    length: 0.6877745621118595
    sides: 16
  position:
  - -0.01682715866451963
  - 0.03460614956111384
  - -0.09957335309246661
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09664547007635416
    radius_y: 0.07731637606108333
    length: 0.21262003416797914
    sides: 16
  position:
  - 0.5387402315187226
  - 0.04597124241626002
  - -0.07048828345716501
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.09018621384655831
    radius_y: 0.20291898115475618
    length: 0.901862138465583
    sides: 16
  position:
  - -0.7483463126466522
  - 0.01751965402690253
  - -0.118066206241769
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.34920704630343147
    - 0.23556413450781644
    - 0.09007233639118037
    chamfer: 0.0
  position:
  - -0.37248282171730884
  - -0.09162385138153972
  - -0.10537980438514491
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- -0.0579278957912534
- -0.06966061945952873
- 0.052538640931117125
