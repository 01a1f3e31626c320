# @package _global_
# The README's first job: TrailTR-small trained on the built-in simulated organic towns on a CPU, and
# validated on a town it never saw (the geographically disjoint split).
#   python -m trailtr_pl.train experiment=quickstart
# Training towns: sim_organic's four plus four grown from the same network seeds with 4- and 5-lane
# roads (sim_organic_plus_wide); validation and test are sim_organic's organic_5 and organic_6. The real
# samples' worst losses are on multi-lane roads, which the small towns lack. Seeds 0 / 1 / 2 of
# 2026-12-20 (docs/sim_to_real.md "Wide roads"): CommonRoad 21.0 / 23.4 / 22.3 AP against 18.6 / 17.1 trained on
# sim_organic alone (tuned baseline 20.8), AV2 20.8 / 19.7 / 21.7 against 21.5 / 19.6 (baseline 14.9), at
# a cost on organic_5 of 45.3 / 44.0 / 44.3 against 47.1 / 45.5. `dataset=sim_organic` trains on the
# four small towns only.
defaults:
  - override /profile: quick
  - override /dataset: sim_organic_plus_wide
  - override /model: trailtr_quickstart  # trailtr_quick + the half-turn ensemble at inference

trainer:
  max_epochs: 8              # 1,600 steps of 4 tiles: 11 to 18 minutes on the 2-core CPUs of these sessions.
                             # 1,200 / 1,400 steps (max_epochs 6 / 7) took 11-12 minutes, but one seed of two
                             # fell below the tuned baseline on CommonRoad (README "Quickstart")
  check_val_every_n_epoch: ${trainer.max_epochs}  # validate once, at the end: a mid-run pass costs half a
                             # minute (`python -m trailtr_pl.bench learning` draws the learning curve)
