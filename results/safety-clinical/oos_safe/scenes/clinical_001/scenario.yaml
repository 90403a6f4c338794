# resolved copy of results/safety-clinical/oos_safe/scene_files/306ca1c036f58406-seed202/clinical_001.yaml (sha256 d96071c25f3dab691fdd5cf2a6d7c91449f8b863198d4aee78b61d74497f70a9), kept with the run
name: clinical_001
obstacles:
- name: table_top
  box:
    size:
    - 2.8
    - 0.5
    - 0.06
    chamfer: 0.0
  position:
  - -0.6605636073088821
  - 0.023951878408862357
  - -0.24879392741046893
  rpy:
  - 0.016002144434345385
  - -0.005636042798455376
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
    radius: 0.0987856033898189
    radius_y: 0.17961018798148892
    length: 0.6286356579352111
    sides: 16
  position:
  - 0.021642881628600646
  - 0.01791684225437061
  - -0.056318233760435564
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: head
  cylinder:
    radius: 0.0901650413794242
    radius_y: 0.07213203310353936
    length: 0.19836309103473324
    sides: 16
  position:
  - 0.6020626265243139
  - 0.037416927805078215
  - -0.09505347057646883
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: legs
  cylinder:
    radius: 0.08460728626851392
    radius_y: 0.19036639410415632
    length: 0.8460728626851393
    sides: 16
  position:
  - -0.7039084530995576
  - 0.04124202205646148
  - -0.11378375177464119
  rpy:
  - 0.0
  - 1.5707963267948966
  - 0.0
  colour: '#d6b296'
- name: drape_0
  box:
    size:
    - 0.2611777459028988
    - 0.12391467914075943
    - 0.04605409351072717
    chamfer: 0.0
  position:
  - 0.13808364590741085
  - 0.02998231705033677
  - -0.020829805613024943
  rpy:
  - 0.0
  - 0.0
  - 0.0
start_q:
- 0.13045841536140526
- 0.0295409978016124
- -0.05345877714527419
