# The training towns of sim_organic and of sim_organic_wide together (8 towns: up to 3 lanes, and with
# 4- and 5-lane roads), validation and test = sim_organic's organic_5 and organic_6 exactly. Augmented
# training draws each tile's town uniformly, so each half gets half of the tiles.
defaults:
  - sim_organic@organic
  - sim_organic_wide@wide
  - _self_

name: sim_organic_plus_wide
splits:
  train:
    _target_: trailtr_pl.sources.combined.CombinedSource
    sources:
      town: ${dataset.organic.splits.train}
      wide: ${dataset.wide.splits.train}
  val: ${dataset.organic.splits.val}
  test: ${dataset.organic.splits.test}
