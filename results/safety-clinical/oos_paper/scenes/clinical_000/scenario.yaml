# resolved copy of results/safety-clinical/oos_paper/scene_files/306ca1c036f58406-seed202/clinical_000.yaml (sha256 6f2bfa369930a3fdfcaaa8331aca77d69b8b211c5468f8e793d19b9b0af211f1), kept with the run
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
  - -0.7499184905523382
  - 0.003091635030853891
  - -0.24374845335490425
  rpy:
  - -0.017166411940302773
  - -0.004272024871374088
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
    radius: 0.093924193870555
    radius_y: 0.1707712615828273
    length: 0.5976994155398954
    sides: 16
  position:
  - 0.07437107513220018
  - -0.010311822699693718
  - -0.09689767858303792
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09799511960306317
    radius_y: 0.07839609568245054
    length: 0.21558926312673898
    sides: 16
  position:
  - 0.5320875539556974
  - -0.009831984879145196
  - -0.07945737306794548
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.08575739637157709
    radius_y: 0.19295414183604842
    length: 0.8575739637157709
    sides: 16
  position:
  - -0.7560724784089552
  - 0.029728975289469342
  - -0.08528664758874108
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
start_q:
- 0.14583794577435563
- -0.02273544231811668
- 0.016090235727091742
