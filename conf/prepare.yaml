# `python -m trailtr_pl.prepare dataset=NAME`: the training config, with its own output folder.
defaults:
  - train
  - _self_

task_name: prepare
# Build every source split again, replacing its cache folder (the cache key already follows the config
# and the raw files' paths, sizes and modification times; this is for anything else).
rebuild: false
hydra:
  help:
    app_name: python -m trailtr_pl.prepare
    header: |
      == python -m trailtr_pl.prepare ==
      Build (or reuse from the cache) the trail datasets of a dataset preset and print their summary.
      The cache follows the config and the raw files; rebuild=true builds again regardless.

      Override any key as key=value; keys not in the config need a + prefix (+trainer.max_steps=5).
      Quote values with spaces or non-ASCII characters for Hydra and the shell: 'dataset.path="/my data"'.
