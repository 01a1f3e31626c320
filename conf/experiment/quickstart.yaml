# @package _global_
# The README's first job: TrailTR-small trained on the built-in simulated organic towns on a CPU, and
# validated on a town it never saw (the geographically disjoint split).
#   python -m trailtr_pl.train experiment=quickstart
defaults:
  - override /profile: quick
  - override /dataset: sim_organic
  - override /model: trailtr_quickstart  # trailtr_quick + the half-turn ensemble at inference

trainer:
  max_epochs: 8              # 1,600 steps of 4 tiles: about 13 minutes on the slowest quiet 2-core CPU of
                             # these sessions, with the model's 10 decoder points (README "Quickstart")
  check_val_every_n_epoch: ${trainer.max_epochs}  # validate once, at the end: a mid-run pass costs half a
                             # minute (`python -m trailtr_pl.bench learning` draws the learning curve)
