# @package _global_
# The quickstart recipe on twice its schedule: 3,200 steps of 4 tiles, about 30 minutes on a quiet
# 2-core CPU. What the learning curve of the quickstart says more CPU time buys.
#   python -m trailtr_pl.train experiment=quickstart_long
defaults:
  - quickstart

trainer:
  max_epochs: 16
  check_val_every_n_epoch: 8
