# resolved copy of $TMPDIR/igtbench-scenes/306ca1c036f58406-seed305/clinical_005.yaml (sha256 0a902e489200f44fa338c2170006f377c34957ec4eddc33300369e3f7da18b43), kept with the run
name: clinical_005
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.668317294939754
  - 0.004699721152894153
  - -0.20899801604845775
  rpy:
  - 0.01743521041155866
  - -0.008758548947422048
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
    radius: 0.11884691682513414
    radius_y: 0.2160853033184257
    length: 0.7562985616144899
    sides: 16
  position:
  - 0.04918765389655341
  - 0.03276764498609576
  - -0.08351881213051564
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.09793403986051497
    radius_y: 0.07834723188841197
    length: 0.21545488769313292
    sides: 16
  position:
  - 0.4578106820503116
  - 0.02092388277990237
  - -0.08969096899904708
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.07160992527929888
    radius_y: 0.16112233187842248
    length: 0.7160992527929889
    sides: 16
  position:
  - -0.6507307222063368
  - 0.040773996430996065
  - -0.09481854711085874
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
start_q:
- -0.07293950576436621
- -0.0745769810611922
- 0.02496194976102009
