# `python -m trailtr_pl.prepare dataset=NAME`: the training config, with its own output folder.
defaults:
  - train
  - _self_

task_name: prepare
# Build every source split again, replacing its cache folder (the cache key already follows the config
# and the raw files' paths, sizes and modification times; this is for anything else).
rebuild: false
