# Scene 5 of the family 'clinical' drawn with seed 202: start 0.107 m from the nearest obstacle (detector/housing - torso).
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
  - -0.6991024518180444
  - 0.02488445572794369
  - -0.23802991059367534
  rpy:
  - -0.000307975252477638
  - -0.004193306103249135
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
    radius: 0.12575886977128634
    radius_y: 0.22865249049324787
    length: 0.8002837167263676
    sides: 16
  position:
  - -0.0813922365536429
  - 0.03154350541666184
  - -0.07885854536483296
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.0988067079069406
    radius_y: 0.07904536632555248
    length: 0.21737475739526932
    sides: 16
  position:
  - 0.5907615208060211
  - -0.01626942565841033
  - -0.10977889340370077
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.07546737971965238
    radius_y: 0.16980160436921785
    length: 0.7546737971965238
    sides: 16
  position:
  - -0.7982476671802609
  - 0.045039254553833535
  - -0.1288739726839489
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.31011786183086715
    - 0.12921788408540508
    - 0.04944841993898669
    chamfer: 0.0
  position:
  - -0.16376456882812607
  - 0.03161688967177412
  - -0.04548005900397785
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- -0.06188448894105249
- 0.05600385493030588
- 0.09337375254629754
