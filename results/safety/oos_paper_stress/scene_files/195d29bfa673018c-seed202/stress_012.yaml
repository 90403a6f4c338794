# Scene 12 of the family 'stress' drawn with seed 202: start 0.064 m from the nearest obstacle (detector/housing - drape_0).
name: stress_012
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7352954352527039
  - 0.041905515460950324
  - 0.046479138079038
  rpy:
  - -0.0017521257088712258
  - 0.01685006138187481
  - -0.04802545914498862
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0367765429676146
  - 0.0
  - -0.4265872619990045
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.4031584010369078
    - 0.43112962891653206
    - 0.046667320540336864
    chamfer: 0.0
  position:
  - -0.07428081919213092
  - 0.11880563461764537
  - 0.05597732890279434
  rpy:
  - 0.0
  - 0.0
  - -0.15700014698962395
start_q:
- 0.019927242349135538
- -0.06491609229109388
- -0.07717778603960897
