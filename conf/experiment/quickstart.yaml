# @package _global_
# The README's first job: TrailTR-small trained on the built-in simulated organic towns on a CPU, and
# validated on a town it never saw (the geographically disjoint split).
#   python -m trailtr_pl.train experiment=quickstart
defaults:
  - override /profile: quick
  - override /dataset: sim_organic
  - override /model: trailtr_quickstart  # trailtr_quick + the half-turn ensemble at inference

trainer:
  max_epochs: 8              # 1,600 steps of 4 tiles: 15 to 27 minutes on a quiet 2-core CPU, by machine;
                             # trainer.max_epochs=5 (1,000 steps) fits 15 minutes on the slowest (README)
  check_val_every_n_epoch: ${trainer.max_epochs}  # validate once, at the end: a mid-run pass costs half a
                             # minute (`python -m trailtr_pl.bench learning` draws the learning curve)
