# Tiles, trail grid and loaders (trailtr_pl.data.datamodule.TrailDataModule).
# Split folders: each entry is a trail dataset folder or a folder of them. The train entry point may
# instead pass `prepare_fn` (the dataset cache of the `dataset` preset), which overrides these lists.
_target_: trailtr_pl.data.datamodule.TrailDataModule
train_dirs: []
val_dirs: []
test_dirs: []
train_weights: null          # one per train_dirs entry; null: every dataset equally likely

# Tile geometry (paper: 60 m x 30 m at 0.3 m -> 200 x 100 cells). These keys, the trail grid below and
# num_points are gathered into the top-level `grid` node (a trailtr_pl.grid.GridSpec), which the data
# module receives as `grid`; `trailtr_pl.config.build_datamodule` leaves them out of its other arguments.
tile_width_m: 60.0
tile_height_m: 30.0
resolution_m: 0.3

# Trail grid (paper section 3.1); bins/speed_channel/sigma are top-level keys of train.yaml. A model
# config may carry its own smoothing, model.grid_sigma (the tuned rule-based baseline does), which then
# wins over the top-level sigma.
bins: ${bins}
speed_channel: ${speed_channel}
sigma: ${first_not_null:${oc.select:model.grid_sigma,null},${sigma}}
normalise: none              # none | log1p (of the direction counts)
min_speed_mps: 1.0           # slower segments (parked vehicles) are not rasterised
min_footprint_m: null        # footprint width floor; null: one cell
speed_scale_mps: 1.0         # the speed channel is mean speed / this (1: m/s, as in the paper)
trail_interval_s: null       # thin trails to one point per this many seconds before drawing them (null: as recorded);
                             # 0.5 is the simulation's rate (docs/sim_to_real.md, "Earlier real-data reports", measured it)

# Augmentation (training): random centre near lanes, rotation in [-pi, pi), a random share of the trails.
augment: true
keep_fraction: [0.3, 1.0]
keep_fraction_scale: uniform # uniform | log (log-uniform in keep_fraction; see the block below)
tiles_per_epoch: 2000
val_stride_fraction: 1.0     # validation/test tiling stride, as a fraction of the tile size
rotate_eval_tiles: false     # validation/test tiles each turned by a random angle (fixed by the seed)

# Ground truth: lanes without trail support are removed; paths resampled to num_points.
min_support_fraction: 0.5
yaw_tolerance_deg: 30.0
support_min_speed_mps: 1.0
min_kept_support_fraction: null  # augmented tiles: drop GT with less of its length in the kept trails' mask
num_points: 20
max_paths: 200

# Domain randomisation of the augmented training tiles (issue 15, item 2; trailtr_pl.data.randomise).
# Every switch is off here, so tiles are exactly those without it; conf/experiment/quickstart_dr.yaml
# turns them on with ranges taken from the trail-statistics report (README). Besides the block below,
# `keep_fraction_scale: log` with a wide `keep_fraction` spans the real trail densities. Validation and
# test tiles are never randomised. The GT filter `min_kept_support_fraction` is computed on the kept
# trails after they are moved.
trail_randomisation:
  lateral_offset_mean_m: 0.0   # mean of a per-trail constant sideways shift (m, + towards the kerb)
  lateral_offset_std_m: 0.0    # its std (m)
  wander_amplitude_m: [0.0, 0.0]     # per-trail amplitude of a slow sinusoidal sideways wander (uniform, m)
  wander_wavelength_m: [30.0, 150.0] # its wavelength along the trail (log-uniform, m)
  max_lateral_m: 3.0           # the shift (offset + wander) is clipped to +- this (m)
  position_jitter_m: [0.0, 0.0]      # per-trail std of isotropic per-point position noise (uniform, m)
  yaw_noise_deg: [0.0, 0.0]          # per-trail std of per-segment yaw noise (uniform, degrees)
  turn_cut_m: [0.0, 0.0]       # per-trail inward cut of turns across the opposing traffic (uniform, m; added before the clip)
  turn_cut_radius_m: 20.0      # turns at least this sharp (radius, m) get the whole cut, wider ones a share of it
# Short recordings: this share of the augmented tiles keeps only the segments recorded within one time
# window, log-uniform in `seconds`, centred on a random segment's start time (trailtr_pl.data.randomise).
# Real scenes last seconds, a simulated town 15 minutes; the GT filter above then drops the lanes the
# window leaves without evidence. Off here (probability 0).
recording_window:
  probability: 0.0
  seconds: [8.0, 60.0]

batch_size: 8
num_workers: 4
persistent_workers: true
pin_memory: true
seed: ${seed}
