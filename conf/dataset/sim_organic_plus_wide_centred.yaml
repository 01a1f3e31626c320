# sim_organic_plus_wide with half of its training towns driven without SUMO's sublane model
# (lateral_resolution_m: -1, SUMO's own value for "off"): there every vehicle drives on its lane's centre
# line and changes lanes in one step, so those towns' trails form narrow bands on the lane centres. Why
# (issue 15, lateral behaviour): with the sublane model every simulated town puts its drivers +0.22 m to
# the kerb side with a p5-p95 spread of -0.87 to +1.07 m (trail_stats), while CommonRoad's NGSIM arterial
# USA_Lanker-1_1 spreads only -0.49 to +0.31 m, and there every learned checkpoint so far lost to the
# rule-based baseline by 20 to 38 AP (docs/sim_to_real.md, "Lane-centred towns"). The two kinds of town
# together span both. Validation and test stay sim_organic's organic_5 and organic_6 (sublane model on).
# Measured (2026-12-24, two seeds of experiment=quickstart): road-lane offsets +0.09 m median (CommonRoad
# +0.09), but no gain: AV2 -1.5 / -1.1 AP, CommonRoad -3.7 / +2.8 AP and map F1 0.02 lower for both,
# USA_Lanker-1_1 +4.8 / +7.4 AP (still 23-31 behind the baseline). Kept for further runs, not used by a recipe.
defaults:
  - sim_organic_plus_wide
  - _self_

name: sim_organic_plus_wide_centred
organic:
  splits:
    train:
      towns:
        - {name: organic_1, network_seed: 1, network: {kind: random, iterations: 60}}
        - {name: organic_2, network_seed: 2, network: {kind: random, iterations: 60}, simulation: {lateral_resolution_m: -1}}
        - {name: organic_3, network_seed: 3, network: {kind: random, iterations: 60, min_distance_m: 100.0}}
        - {name: organic_4, network_seed: 4, network: {kind: random, iterations: 50, on_grid: true}, simulation: {lateral_resolution_m: -1}}
wide:
  splits:
    train:
      towns:
        - {name: organic_wide_1, network_seed: 1, network: {kind: random, iterations: 60, road_types: wide}, simulation: {lateral_resolution_m: -1}}
        - {name: organic_wide_2, network_seed: 2, network: {kind: random, iterations: 60, road_types: wide}}
        - {name: organic_wide_3, network_seed: 3, network: {kind: random, iterations: 60, min_distance_m: 100.0, road_types: wide}, simulation: {lateral_resolution_m: -1}}
        - {name: organic_wide_4, network_seed: 4, network: {kind: random, iterations: 50, on_grid: true, road_types: wide}}
