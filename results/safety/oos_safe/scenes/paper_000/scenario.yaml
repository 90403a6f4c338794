# resolved copy of results/safety/oos_safe/scene_files/04df92cc2580f266-seed202/paper_000.yaml (sha256 fcdff8b5d9a34bbe6b55c70b9964cc45b2ca3137f274ee3d67508c990a63b498), kept with the run
name: paper_000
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
  - 0.005152725051423154
  - -0.024790377795753542
  rpy:
  - -0.02574961791045416
  - -0.004272024871374088
  - 0.02630073971577905
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0128144624339
  - 0.0
  - -0.4468976785830379
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.3636532194224704
    - 0.27050404536256445
    - 0.05665115231846542
    chamfer: 0.0
  position:
  - -0.1602074168698152
  - -0.015181196022388044
  - 0.07189159011578775
  rpy:
  - 0.0
  - 0.0
  - -0.47702880272031367
start_q:
- 0.14583794577435563
- -0.02273544231811668
- 0.016090235727091742
