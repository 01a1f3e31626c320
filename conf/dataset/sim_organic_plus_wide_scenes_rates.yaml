# sim_organic_plus_wide_scenes with every town recorded at a real sensor's rate: the eight fleet towns
# at 10, 5 and 2 Hz as in sim_organic_plus_wide_rates, and the four roadside-scene towns at 10 Hz and
# 5 Hz, the rates of the recordings they imitate (CommonRoad's NGSIM scenes record at 10 Hz, its inD and
# MONA scenes at 5 Hz; roadside recordings at 2 Hz do not occur in the real samples).
# Why (issue 15, trail statistics): the gap between consecutive samples is the one statistic that the
# 0.5 s towns of sim_organic_plus_wide_scenes do not cover at all (0 % of the real gaps of either shared
# sample inside the simulated p1-p99; README "Simulated training data against the real samples").
# Validation and test stay at 0.5 s, as in every preset, so organic_5 scores compare.
defaults:
  - sim_organic_plus_wide_scenes
  - sim_organic_plus_wide_rates  # after the scene preset: replaces the fleet towns, keeps the scene towns
  - _self_

name: sim_organic_plus_wide_scenes_rates
splits:
  train:
    sources:
      scenes:
        towns:
          - {name: organic_scenes_1, network_seed: 1, sim_seed: 1, network: {kind: random, iterations: 60}, simulation: {step_s: 0.1}}
          - {name: organic_scenes_3, network_seed: 3, sim_seed: 1, network: {kind: random, iterations: 60, min_distance_m: 100.0}, simulation: {step_s: 0.2}}
          - {name: organic_wide_scenes_2, network_seed: 2, sim_seed: 1, network: {kind: random, iterations: 60, road_types: wide}, simulation: {step_s: 0.1}}
          - {name: organic_wide_scenes_4, network_seed: 4, sim_seed: 1, network: {kind: random, iterations: 50, on_grid: true, road_types: wide}, simulation: {step_s: 0.2}}
