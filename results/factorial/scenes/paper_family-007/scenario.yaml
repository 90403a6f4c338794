# resolved copy of $TMPDIR/igtbench-scenes/04df92cc2580f266-seed303/paper_007.yaml (sha256 0401661ddf16c57f1c2ff0830d2d05b79822f610dd9c600ba2cfc51910bc42b6), kept with the run
name: paper_007
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7385018548835951
  - -0.008234130771790013
  - -0.015268460698745075
  rpy:
  - -0.02504381723722122
  - -0.00031738115570228986
  - -0.04826199951399601
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0761741765301809
  - 0.0
  - -0.40096198434757074
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- -0.03872667760077765
- -0.08855755165898607
- -0.08032642907077875
