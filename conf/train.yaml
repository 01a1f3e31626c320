# `python -m trailtr_pl.train [group=option ...] [key=value ...]`
# Groups: dataset, sensor_source, data, model, module, trainer, callbacks, logger, profile, experiment.
defaults:
  - _self_
  - hydra: default
  - paths: default
  - dataset: sim_organic
  - sensor_source: ground_truth
  - data: default
  - model: trailtr
  - module: default
  - trainer: default
  - callbacks: default
  - logger: tensorboard
  - profile: none
  - experiment: null

task_name: train
seed: 0

# The trail grid (paper section 3.1). Plain keys, not groups, so `bins=6 sigma=2` work on the command
# line and in `--multirun sigma=1,2,4,8`.
bins: 6
speed_channel: true
sigma: 2.0

# The one owner of the tile grid (trailtr_pl.grid.GridSpec), built once per run: data, model, loss,
# metric and maps all take it. Set its values through the keys above and data.tile_width_m,
# data.tile_height_m, data.resolution_m, data.num_points, data.normalise, ... (conf/data/default.yaml).
grid:
  _target_: trailtr_pl.grid.GridSpec
  tile_width_m: ${data.tile_width_m}
  tile_height_m: ${data.tile_height_m}
  resolution_m: ${data.resolution_m}
  bins: ${bins}
  speed_channel: ${speed_channel}
  sigma: ${data.sigma}               # the top-level sigma, or the model's own grid_sigma (rule_based)
  normalise: ${data.normalise}
  min_speed_mps: ${data.min_speed_mps}
  min_footprint_m: ${data.min_footprint_m}
  speed_scale_mps: ${data.speed_scale_mps}
  num_points: ${data.num_points}     # GT points per line and the network's m: one value, so they cannot disagree
  trail_interval_s: ${data.trail_interval_s}

# Resume: a checkpoint path, or `last` for the last checkpoint of this run folder.
ckpt_path: null
# Fine-tune: start the network from this checkpoint's weights (same grid and model), with a fresh
# optimiser, schedule and step count. Not together with ckpt_path.
init_weights: null
# Evaluate the best checkpoint on the test split after training.
test: false
hydra:
  help:
    app_name: python -m trailtr_pl.train
    header: |
      == python -m trailtr_pl.train ==
      Train TrailTR (or fit nothing for model=rule_based) on a dataset preset; writes checkpoints and
      metrics.json into the run folder. A kill (SIGTERM, Ctrl+C) writes checkpoints/last.ckpt and
      prints the command that resumes with ckpt_path=last.

      Override any key as key=value; keys not in the config need a + prefix (+trainer.max_steps=5).
      Quote values with spaces or non-ASCII characters for Hydra and the shell: 'dataset.path="/my data"'.
