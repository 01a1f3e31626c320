# `python -m trailtr_pl.evaluate ckpt=PATH dataset=... [split=val|test]`
# The grid settings (bins, speed channel, sigma, tile size, resolution) come from the checkpoint;
# the dataset is whatever this config selects, e.g. `dataset=folder dataset.path=DIR`.
# `model=rule_based` needs no checkpoint.
defaults:
  - train
  - _self_

task_name: evaluate
ckpt: null
# Inference-time post-processing of a learned checkpoint, overriding what it was trained with:
# nms_distance_m, support_scale, ridge_search_m, ridge_rescore, ridge_nearest_ratio, ridge_fill_gaps, spacing_penalty, tile_score_power, half_turn_ensemble (null switches one off), e.g. +inference.ridge_search_m=1.0
inference: {}
split: val
# Draw this many best and worst tiles (by per-tile AP) as PNGs into the run folder; 0 draws none.
example_tiles: 0
# Cap on tiles (null: all), for a quick look at a large split.
max_tiles: null
hydra:
  help:
    app_name: python -m trailtr_pl.evaluate
    header: |
      == python -m trailtr_pl.evaluate ==
      Tile-level Centerline AP (plain, directed, masked) of a checkpoint (ckpt=PATH) or of
      model=rule_based on a split (split=val|test) of any dataset preset or trail-format folder
      (dataset=folder dataset.path=DIR).

      Override any key as key=value; keys not in the config need a + prefix (+trainer.max_steps=5).
      Quote values with spaces or non-ASCII characters for Hydra and the shell: 'dataset.path="/my data"'.
