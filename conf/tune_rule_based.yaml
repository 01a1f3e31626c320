# `python -m trailtr_pl.tune_rule_based experiment=quickstart [tune.max_tiles_per_town=N] [tune.rounds=R]`
# Coordinate descent of the rule-based baseline's settings on the grid tiles of the TRAIN split (never
# on validation). Starts from conf/model/rule_based.yaml; writes results.json and results.md into the
# run folder. The best settings belong in conf/model/rule_based.yaml.
defaults:
  - train
  - override model: rule_based
  - _self_

task_name: tune_rule_based

tune:
  metric: AP                 # what is maximised: AP (plain), AP_directed or AP_masked
  rounds: 2                  # passes over the keys; stops early after a pass that changes nothing
  max_tiles_per_town: null   # evenly spread subset of each training town's grid tiles; null: all of them
  batch_size: 16
  # Tried values, one key at a time, in this order. `sigma` is the grid smoothing in cells (the rule-based
  # model's model.grid_sigma); the other keys are model.net arguments (RuleBasedExtractor).
  # score_scale is not searched: scores are 1 - exp(-density / score_scale), a monotone map, so it leaves
  # the ranking, hence AP, unchanged, except that small scales saturate scores at the clip and make ties
  # (it matters for predict's score_threshold). Replace the space with `~tune.space '+tune.space={...}'`.
  # A first search over sigma [0.5, 1, 1.5, 2], density_threshold [0.25 .. 8], min_length_m [2, 3, 5, 8],
  # spur_length_m [0.5, 1.5, 3], cover_radius_m [1, 1.5, 2.5], link_gap_m [2, 4, 8], smooth_window
  # [1, 3, 5, 9], max_hole_px [4, 16, 64] ended on the edge of six of these ranges; they are wider here.
  space:
    sigma: [0.0, 0.25, 0.5, 1.0, 1.5, 2.0]
    density_threshold: [0.25, 0.5, 0.75, 1.0, 2.0]
    min_length_m: [3.0, 5.0, 8.0, 12.0]
    spur_length_m: [0.0, 0.5, 1.0, 1.5, 3.0]
    cover_radius_m: [1.0, 1.5, 2.5, 3.5]
    link_gap_m: [2.0, 4.0, 8.0, 12.0]
    smooth_window: [1, 3, 5, 9]
    max_hole_px: [2, 4, 16, 64]
    merge_neighbour_bins: [true, false]
