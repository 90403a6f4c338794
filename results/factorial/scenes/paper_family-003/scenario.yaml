# resolved copy of $TMPDIR/igtbench-scenes/04df92cc2580f266-seed303/paper_003.yaml (sha256 a83ab2d2936b4c1e134f58d7c27d29b888007cd86662cb811b968bf1ed7b427e), kept with the run
name: paper_003
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.7459873063438995
  - -0.03886654657025196
  - 0.01862205216208513
  rpy:
  - -0.010310182456447672
  - -0.009402210000779095
  - 0.011086748509542277
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.085523514615988
  - 0.0
  - -0.41310277048361255
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- -0.07666436399553246
- -0.005948196090363539
- -0.03103008918344974
