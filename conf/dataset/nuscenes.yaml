# nuScenes, original split: the official train/val scene lists of the nuscenes-devkit, shipped with the
# package (scenes: train / val; also test, mini_train, mini_val -- mini_* need version=v1.0-mini).
# scenes also takes a text file (one scene name per line, # comments) or a list of names.
name: nuscenes
splits:
  train:
    _target_: trailtr_pl.sources.nuscenes.NuScenesSource
    root: ${paths.data_root}/nuscenes
    version: v1.0-trainval
    scenes: train
    keyframes_only: false
    lane_margin_m: 30.0
    workers: 1
  val:
    _target_: trailtr_pl.sources.nuscenes.NuScenesSource
    root: ${paths.data_root}/nuscenes
    version: v1.0-trainval
    scenes: val
    keyframes_only: false
    lane_margin_m: 30.0
    workers: 1
