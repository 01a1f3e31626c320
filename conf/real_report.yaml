# `python -m trailtr_pl.real_report ckpt=PATH [datasets=[av2,commonroad]] [paths.data_root=DIR] [split=val]`
# A checkpoint and the tuned rule-based baseline side by side on real recordings: tile AP (evaluate) and
# whole-area map F1 / topology F1 (predict + evaluate_map) per dataset and per recording. Writes
# real_report.md and real_report.json (and the maps, maps/<dataset>/<model>/<recording>) into the run folder.
# The grid (tile size, resolution, bins, speed channel, points per line) is the checkpoint's; the baseline
# runs on it with its own tuned smoothing (baseline.grid_sigma), so both are scored on the same tiles
# against the same GT lines. Without ckpt the baseline alone runs, on this config's grid.
defaults:
  - train
  - model@baseline: rule_based   # the tuned baseline (conf/model/rule_based.yaml); baseline.net.<key>=... changes it
  - _self_

task_name: real_report
ckpt: null
# A second checkpoint (same grid), scored beside ckpt and compared with it on the same tiles and maps,
# bootstrap included: e.g. two recipes, or two seeds. null: none.
reference_ckpt: null
# Inference-time post-processing of the checkpoint, overriding what it was trained with (as in evaluate):
# nms_distance_m, support_scale, ridge_search_m, ridge_rescore, ridge_nearest_ratio, ridge_fill_gaps, spacing_penalty, tile_score_power (null switches one off), e.g. +inference.ridge_search_m=1.0
inference: {}
baseline_enabled: true     # false: the checkpoint alone
# Two ceiling rows per dataset (metrics/ceiling.py): its GT lines cut to the trail mask, and also snapped onto
# the trail ridge as the checkpoint snaps its lines, each at score 1, on the checkpoint's grid. Their AP is
# what a model that draws exactly what the trails show could reach there (tile AP only; no maps).
ceilings: true
# Each entry: a dataset preset of conf/dataset without a defaults list (av2, commonroad, nuscenes, nuplan, ...;
# read from ${paths.data_root}/<dataset>), or a trail dataset folder (or a folder of them), e.g. a converted one.
datasets: [av2, commonroad]
split: val                 # the real presets define train and val (the same recordings when no list is given)
rebuild: false             # as in prepare: build the source splits again
device: auto               # auto (cuda when available), cpu or cuda
progress: true
paths:
  # The shared real samples next to the repository, unless TRAILTR_DATA_ROOT says otherwise.
  data_root: ${oc.env:TRAILTR_DATA_ROOT,${paths.root_dir}/../shared/data/real}
map:                       # predict's settings (conf/predict.yaml), the same for both models
  stride_fraction: 0.5
  score_threshold: 0.1     # predict's defaults, chosen on the validation town (README, "Whole-area maps")
  min_support_fraction: 0.7   # predict's trail-support filter of lane pieces (null: off)
  # More score thresholds to score every map at, each stitched again from the same stored tile predictions
  # (no tile is inferred twice): a table of how far map F1 moves with the threshold, e.g. [0.15,0.2,0.3].
  # For reading the figures, not for choosing: the defaults were chosen on a simulated validation town.
  other_score_thresholds: []
  block_m: 240.0
  batch_size: 8
  trail_chunk_rows: 200000
metric:                    # evaluate_map's settings (conf/evaluate_map.yaml)
  tol_m: 1.0
  max_angle_deg: 45.0
  end_window_m: 3.0
  slack_m: 5.0
  unmapped_m: 5.0           # map length beyond every GT lane by this much is reported apart
  supported_only: true
  min_support_fraction: 0.5
# Paired bootstrap of checkpoint minus baseline (metrics/bootstrap.py): how much of a difference on these
# small samples is the data's luck. Each draw redraws the tiles (for AP) and square blocks of every
# recording's map (for map F1) with replacement and scores both models on it. draws: 0 switches it off.
bootstrap:
  draws: 2000
  level: 0.95              # the percentile interval's coverage
  block_m: 50.0            # side of the map blocks: lanes a block apart share little, and AV2 keeps ~50 of them
  seed: 0
  ap_margin: 10.0          # AP points: also the share of draws ahead by more (the sim-to-real issue's target); null: off
hydra:
  help:
    app_name: python -m trailtr_pl.real_report
    header: |
      == python -m trailtr_pl.real_report ==
      Tile AP and map F1 of a checkpoint (ckpt=PATH) and of the tuned rule-based baseline on real
      recordings (datasets=[av2,commonroad] under paths.data_root, or trail dataset folders), per
      dataset and per recording; writes real_report.md and real_report.json into the run folder.

      Override any key as key=value; keys not in the config need a + prefix (+inference.ridge_search_m=1.0).
      Quote values with spaces or non-ASCII characters for Hydra and the shell: 'dataset.path="/my data"'.
