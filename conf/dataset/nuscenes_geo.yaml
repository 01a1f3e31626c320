# nuScenes, geographically disjoint split of Lilja et al. 2024 (scene lists shipped with the package).
name: nuscenes_geo
# 143 of the 918 geo-split scenes are official *test* scenes, whose annotations are not public, so
# v1.0-trainval lacks them: they are skipped (with a printed count) rather than failing the build.
missing_scenes_policy: skip
splits:
  train:
    _target_: trailtr_pl.sources.nuscenes.NuScenesSource
    root: ${paths.data_root}/nuscenes
    version: v1.0-trainval
    scenes: geo_train
    missing_scenes: ${...missing_scenes_policy}
    keyframes_only: false
    lane_margin_m: 30.0
    workers: 1
  val:
    _target_: trailtr_pl.sources.nuscenes.NuScenesSource
    root: ${paths.data_root}/nuscenes
    version: v1.0-trainval
    scenes: geo_val
    missing_scenes: ${...missing_scenes_policy}
    keyframes_only: false
    lane_margin_m: 30.0
    workers: 1
  test:
    _target_: trailtr_pl.sources.nuscenes.NuScenesSource
    root: ${paths.data_root}/nuscenes
    version: v1.0-trainval
    scenes: geo_test
    missing_scenes: ${...missing_scenes_policy}
    keyframes_only: false
    lane_margin_m: 30.0
    workers: 1
