# Scene 13 of the family 'stress' drawn with seed 202: start 0.059 m from the nearest obstacle (detector/housing - drape_0).
name: stress_013
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7339218307119871
  - 0.01871861214435422
  - 0.03653417476593923
  rpy:
  - -0.022578766599259115
  - -0.020650929233589008
  - 0.07043916100233907
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.05765818278936
  - 0.0
  - -0.4249364917898697
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.44807590331956126
    - 0.2959843711122844
    - 0.06076153982001288
    chamfer: 0.0
  position:
  - -0.05852108449200888
  - -0.19233583937023147
  - 0.06423274470205506
  rpy:
  - 0.0
  - 0.0
  - -0.28719173443032464
start_q:
- 0.09313043362166973
- -0.014691627448412126
- -0.0903618575805393
