# @package _global_
# A run that finishes on a 2-core CPU: TrailTR-small on a coarser grid, a short schedule.
# Used by experiment=quickstart and, as `profile=quick`, by every sweep in conf/experiment/table*.yaml.
defaults:
  - override /model: trailtr_quick
  - override /trainer: cpu

sigma: 1.0                   # grid smoothing in cells (0.5 m): 33.3 AP against 30.1 with 2 cells at 1,600 steps

data:
  resolution_m: 0.5          # 120 x 60 cells: a third of the paper's pixels, for the CPU
  speed_scale_mps: 10.0      # speed channel in units of 10 m/s, near the scale of the counts
  min_kept_support_fraction: 0.5  # GT lines keep evidence in the trails a tile keeps
  batch_size: 4
  tiles_per_epoch: 800
  num_workers: 2

module:
  lr: 1.0e-3
  backbone_lr_mult: 1.0      # the backbone starts from scratch (no pretrained weights here)
  warmup_steps: 50

trainer:
  max_epochs: 3              # 600 steps: about 5 minutes on a quiet 2-core CPU
  check_val_every_n_epoch: 3
