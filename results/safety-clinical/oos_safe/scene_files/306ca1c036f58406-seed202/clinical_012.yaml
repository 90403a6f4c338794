# Scene 12 of the family 'clinical' drawn with seed 202: start 0.128 m from the nearest obstacle (carc/arc_04 - table_top).
name: clinical_012
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.693934220993798
  - 0.014626930183408868
  - -0.249145216331196
  rpy:
  - 0.007864599187054996
  - -0.003980009546276486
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
    radius: 0.10093826681367787
    radius_y: 0.18352412147941433
    length: 0.6423344251779501
    sides: 16
  position:
  - 0.04777890464607426
  - 0.008859029989666721
  - -0.08954089905745483
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.10531442251541936
    radius_y: 0.0842515380123355
    length: 0.23169172953392259
    sides: 16
  position:
  - 0.6012361047850537
  - -0.03851195227790655
  - -0.0941890792557192
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.08672804520955035
    radius_y: 0.19513810172148827
    length: 0.8672804520955035
    sides: 16
  position:
  - -0.6947765705440426
  - 0.04227169934340644
  - -0.12843134486603294
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.24703050712444874
    - 0.22931599079786888
    - 0.04341598673219462
    chamfer: 0.0
  position:
  - 0.3343716849055689
  - 0.24443088787108175
  - -0.08813401608835839
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- 0.12479162681047137
- -0.0770436406942494
- 0.030978896322002347
