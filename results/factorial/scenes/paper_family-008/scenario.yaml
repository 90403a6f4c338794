# resolved copy of $TMPDIR/igtbench-scenes/04df92cc2580f266-seed303/paper_008.yaml (sha256 cacea2baea5a652feab80e9ceced02f669c1da9df49c335568044d06664cdb85), kept with the run
name: paper_008
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.667721227930113
  - -0.0175065097160131
  - 0.009280106918951049
  rpy:
  - -0.006130864825822119
  - 0.0031545226865734594
  - -0.02708959517362014
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0422833626664838
  - 0.0
  - -0.413507966989767
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- -0.12808108107185384
- 0.07397895551141317
- 0.04079567935971923
