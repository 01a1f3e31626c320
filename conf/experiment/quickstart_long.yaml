# @package _global_
# The quickstart recipe on a longer schedule: 3,200 steps of 4 tiles (the quickstart's 1,200 x 2.7),
# about 30 to 40 minutes on a quiet 2-core CPU. What the learning curve says more CPU time buys.
#   python -m trailtr_pl.train experiment=quickstart_long
defaults:
  - quickstart

trainer:
  max_epochs: 16
  check_val_every_n_epoch: 8
