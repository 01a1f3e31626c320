# sim_organic_plus_wide with the training towns recorded at three sampling rates: 10 Hz (step 0.1 s), 5 Hz
# (0.2 s) and 2 Hz (0.5 s, the other presets' rate), in a 3 : 3 : 2 split of the eight towns. Why
# (issue 15, trail statistics): the gap between consecutive samples is the one statistic the 0.5 s towns
# do not cover at all (0 % of the real gaps inside the simulated p1-p99): AV2 and CommonRoad's NGSIM
# scenes record at 10 Hz, CommonRoad's inD and MONA scenes at 5 Hz, nuScenes' keyframes at 2 Hz. Finer
# sampling cuts a trail into shorter segments; the organic_5 validation town re-simulated at 0.1 s scored
# 49.3 AP with the quickstart model trained at 0.5 s (46.1 at 0.5 s), so the rate itself is no obstacle,
# but a model should have seen the segment lengths it is given. Validation and test stay at 0.5 s, so
# organic_5 scores compare with every other preset.
# Measured (2026-12-21, docs/sim_to_real.md "Training towns at 10, 5 and 2 Hz"): trail_stats against CommonRoad's
# val split puts 100 % of its gaps inside the simulated p1-p99 (0 % before), against AV2's 74 % (its
# other gaps are 0.0995 s, jitter below the exact 0.1 s). Trained with experiment=quickstart_window at
# 3,200 steps (seed 0) it transferred worse than on the 0.5 s towns: organic_5 46.5 AP (48.0), AV2
# 22.9 (25.5), CommonRoad 20.4 (24.7). Two seeds of experiment=quickstart (1,600 steps, 2026-12-24) then
# showed that to be the seed spread: level in tile AP (AV2 -1.8 / -0.2, CommonRoad -2.8 / +3.6,
# sim_organic_short +0.9 / -0.2 against the 0.5 s towns), AV2 map F1 0.013 lower for both. The quickstart
# recipes stay on sim_organic_plus_wide, which every README figure was measured on.
defaults:
  - sim_organic_plus_wide
  - _self_

name: sim_organic_plus_wide_rates
organic:
  splits:
    train:
      towns:
        - {name: organic_1, network_seed: 1, network: {kind: random, iterations: 60}, simulation: {step_s: 0.1}}
        - {name: organic_2, network_seed: 2, network: {kind: random, iterations: 60}, simulation: {step_s: 0.2}}
        - {name: organic_3, network_seed: 3, network: {kind: random, iterations: 60, min_distance_m: 100.0}}
        - {name: organic_4, network_seed: 4, network: {kind: random, iterations: 50, on_grid: true}, simulation: {step_s: 0.1}}
wide:
  splits:
    train:
      towns:
        - {name: organic_wide_1, network_seed: 1, network: {kind: random, iterations: 60, road_types: wide}, simulation: {step_s: 0.2}}
        - {name: organic_wide_2, network_seed: 2, network: {kind: random, iterations: 60, road_types: wide}, simulation: {step_s: 0.1}}
        - {name: organic_wide_3, network_seed: 3, network: {kind: random, iterations: 60, min_distance_m: 100.0, road_types: wide}}
        - {name: organic_wide_4, network_seed: 4, network: {kind: random, iterations: 50, on_grid: true, road_types: wide}, simulation: {step_s: 0.2}}
