# Scene 6 of the family 'clinical' drawn with seed 202: start 0.132 m from the nearest obstacle (detector/housing - torso).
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
  - -0.7098747622920659
  - -0.016055198728563647
  - -0.210602113613578
  rpy:
  - 0.006910638183340024
  - -0.005776762739857977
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
    radius: 0.10366689615041799
    radius_y: 0.1884852657280327
    length: 0.6596984300481145
    sides: 16
  position:
  - 0.09300994668568591
  - 0.030628085891051038
  - -0.07637601418877174
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.10540440129561462
    radius_y: 0.0843235210364917
    length: 0.23188968285035216
    sides: 16
  position:
  - 0.6026231679752767
  - 0.03844279603747894
  - -0.09112834202502006
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.0729173830876896
    radius_y: 0.16406411194730158
    length: 0.729173830876896
    sides: 16
  position:
  - -0.7973312600468163
  - -0.01030746619616825
  - -0.08683395864687746
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.233072844532785
    - 0.2946082143271436
    - 0.0436841258617683
    chamfer: 0.0
  position:
  - -0.10919130916725067
  - 0.2353996677443176
  - -0.05905048097849948
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- -0.08480003967997346
- -0.009290172666971325
- 0.056686236352092995
