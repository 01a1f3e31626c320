# `python -m trailtr_pl.predict ckpt=PATH dataset=folder dataset.path=DIR out=MAP_DIR [update=OLD_MAP_DIR]`
# `model=rule_based` runs without a checkpoint. `region=0/2` builds one of two column ranges;
# `merge=[A,B]` joins region folders into `out`.
defaults:
  - train
  - _self_

task_name: predict
ckpt: null                 # a trailtr_pl.train checkpoint; null: build cfg.model.net (rule_based, or random weights)
# Inference-time post-processing of a learned checkpoint, overriding what it was trained with:
# nms_distance_m, support_scale, ridge_search_m, ridge_rescore, ridge_nearest_ratio, ridge_fill_gaps, spacing_penalty, tile_score_power, half_turn_ensemble (null switches one off), e.g. +inference.ridge_search_m=1.0
inference: {}
out: ???                   # map folder (lanes.geojson, tiles.json, map.png, summary.json)
update: null               # an earlier map folder of the same area: only changed tiles are re-inferred
                           # (other stitch settings, same ckpt: every block re-stitched, no tile re-inferred)
split: test                # which split of the dataset preset holds the trails
region: null               # "k/n": build region k of n (block columns)
merge: null                # list of region folders to merge into `out` (no inference)
stride_fraction: 0.5       # tile stride as a fraction of the tile size
# Chosen together on the validation town organic_5 for two checkpoints (the quickstart and the 3,200-step
# window recipe): geometry F1 0.821 / 0.837 at 0.15 without the filter -> 0.865 / 0.868 at these values,
# topology F1 0.746 / 0.744 -> 0.860 / 0.862 (README "Whole-area maps"). The rule-based map gains too
# (0.757 -> 0.762) and hardly depends on the threshold.
score_threshold: 0.1       # lines scoring below are not mapped
min_support_fraction: 0.7  # a lane piece stays only if trails drive this share of its length in its direction; null: off
block_m: 240.0             # stitching block side (memory of one stitch)
batch_size: 8
trail_chunk_rows: 200000   # trails.parquet is streamed in chunks of this many rows (about 1 KB each in memory)
device: cpu                # cpu or cuda
devices: 1                 # > 1: that many processes (GPUs with device=cuda), one region each, merged at the end
progress: true
hydra:
  help:
    app_name: python -m trailtr_pl.predict
    header: |
      == python -m trailtr_pl.predict ==
      Infer a whole-area driving map from trails: ckpt=PATH (or model=rule_based) dataset=... out=DIR.
      out must be new, empty or an earlier map of this tool; it is never an input dataset.
      update=OLD_MAP re-infers only changed tiles.

      Override any key as key=value; keys not in the config need a + prefix (+trainer.max_steps=5).
      Quote values with spaces or non-ASCII characters for Hydra and the shell: 'dataset.path="/my data"'.
