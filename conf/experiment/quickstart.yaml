# @package _global_
# The README's first job: TrailTR-small trained on the built-in simulated organic towns on a CPU, and
# validated on a town it never saw (the geographically disjoint split).
#   python -m trailtr_pl.train experiment=quickstart
defaults:
  - override /profile: quick
  - override /dataset: sim_organic

trainer:
  max_epochs: 8              # 1,600 steps of 4 tiles: about 15 minutes on a quiet 2-core CPU
  check_val_every_n_epoch: 8 # validate once, at the end: a mid-run pass costs half a minute of the budget
                             # (`python -m trailtr_pl.bench learning` draws the learning curve)

model:
  net:
    # At inference, also decode each tile turned by 180 degrees and fuse the two views' lines
    # (model/half_turn.py). 600-step default runs, 3 seeds: organic_5 +1.9 AP, CommonRoad +1.8, AV2 +0.2
    # (README "Model and training"). Off in the profile so the paper-table sweeps keep the setting they
    # were rerun with; `+inference.half_turn_ensemble=true` turns it on for any checkpoint.
    half_turn_ensemble: true
