# resolved copy of $TMPDIR/igtbench-scenes/195d29bfa673018c-seed306/stress_007.yaml (sha256 3a122eebd3f0dcd0f777bdff0e8c425ae7318fff6fee99dcc07d315ffbebc9f7), kept with the run
name: stress_007
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7138941009158714
  - -0.019365590534275424
  - 0.034539007537993015
  rpy:
  - 0.015754049522955144
  - -0.006730692806956016
  - -0.07114081718882703
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0521588458531088
  - 0.0
  - -0.4069563873594924
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.2988383570895633
    - 0.1588034856781592
    - 0.05824941629202861
    chamfer: 0.0
  position:
  - 0.2919545004401022
  - 0.23694097850136991
  - 0.07103467959542083
  rpy:
  - 0.0
  - 0.0
  - 0.2840287789131095
start_q:
- -0.03734483885610822
- 0.09953782514590859
- 0.07688994707826513
