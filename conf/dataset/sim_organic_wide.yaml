# sim_organic with wide roads in the training towns: the same four network seeds, but every edge draws its
# type from lane_types_wide.typ.xml, which adds 4-lane boulevards and 5-lane freeway-like roads to the
# 1- to 3-lane town types. Why: the real samples' largest losses against the baseline are on CommonRoad's
# NGSIM arterials and freeway (Lankershim, Peachtree, US-101; docs/sim_to_real.md "Wide roads in the
# training towns"), roads wider than any generated town has. Validation and test are sim_organic's
# organic_5 and organic_6 unchanged, so a model trained here compares with the quickstart on the same
# held-out towns.
defaults:
  - sim_organic
  - _self_

name: sim_organic_wide
splits:
  train:
    towns:
      - {name: organic_wide_1, network_seed: 1, network: {kind: random, iterations: 60, road_types: wide}}
      - {name: organic_wide_2, network_seed: 2, network: {kind: random, iterations: 60, road_types: wide}}
      - {name: organic_wide_3, network_seed: 3, network: {kind: random, iterations: 60, min_distance_m: 100.0, road_types: wide}}
      - {name: organic_wide_4, network_seed: 4, network: {kind: random, iterations: 50, on_grid: true, road_types: wide}}
