# `python -m trailtr_pl.show_tiles dataset=NAME n=8 [split=train|val|test]`: PNGs of sample tiles
# (summed density with GT paths, each direction channel, the speed channel) in the run folder.
defaults:
  - train
  - _self_

task_name: show_tiles
n: 8
split: train
hydra:
  help:
    app_name: python -m trailtr_pl.show_tiles
    header: |
      == python -m trailtr_pl.show_tiles ==
      Draw sample tiles of a split (summed density with GT paths, each direction channel, the speed
      channel) as PNGs into the run folder.

      Override any key as key=value; keys not in the config need a + prefix (+trainer.max_steps=5).
      Quote values with spaces or non-ASCII characters for Hydra and the shell: 'dataset.path="/my data"'.
