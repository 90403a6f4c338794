# resolved copy of results/safety/oos_paper/scene_files/04df92cc2580f266-seed202/paper_003.yaml (sha256 2e8df5557744cc13cfbc4c95d58812133ae7f61f1edd933cc31a2c3857bbc1e0), kept with the run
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
  - -0.7006435576434211
  - -0.018504672722866926
  - 0.015013663317442317
  rpy:
  - -0.021578466433509243
  - -0.004773852697320378
  - -0.03472502450502775
- name: pedestal
  box:
    size:
    - 0.5
    - 0.36
    - 0.78
    chamfer: 0.0
  position:
  - -1.0577132776778582
  - 0.0
  - -0.41217547377031466
  rpy:
  - 0.0
  - 0.0
  - 0.0
- name: drape_0
  box:
    size:
    - 0.3294081041333773
    - 0.32286226548496305
    - 0.04273183568351786
    chamfer: 0.0
  position:
  - -0.3147921266794471
  - 0.1040753301904403
  - 0.06672005593394612
  rpy:
  - 0.0
  - 0.0
  - 0.038496373496204384
start_q:
- 0.059002849257514645
- -0.06521253343034969
- -0.0019188267425070266
