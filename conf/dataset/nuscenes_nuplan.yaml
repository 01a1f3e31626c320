# Paper Table 1: train on nuScenes geographic train + nuPlan train, validate on nuScenes geographic val.
name: nuscenes_nuplan
splits:
  train:
    _target_: trailtr_pl.sources.combined.CombinedSource
    sources:
      nuscenes:
        _target_: trailtr_pl.sources.nuscenes.NuScenesSource
        root: ${paths.data_root}/nuscenes
        version: v1.0-trainval
        scenes: geo_train
        missing_scenes: skip       # official test scenes of the geo split are not in v1.0-trainval
        lane_margin_m: 30.0
        workers: 1
      nuplan:
        _target_: trailtr_pl.sources.nuplan.NuPlanSource
        root: ${paths.data_root}/nuplan
        logs: train
        lane_margin_m: 30.0
        workers: 1
  val:
    _target_: trailtr_pl.sources.nuscenes.NuScenesSource
    root: ${paths.data_root}/nuscenes
    version: v1.0-trainval
    scenes: geo_val
    missing_scenes: skip       # official test scenes of the geo split are not in v1.0-trainval
    lane_margin_m: 30.0
    workers: 1
  test:
    _target_: trailtr_pl.sources.nuscenes.NuScenesSource
    root: ${paths.data_root}/nuscenes
    version: v1.0-trainval
    scenes: geo_test
    missing_scenes: skip       # official test scenes of the geo split are not in v1.0-trainval
    lane_margin_m: 30.0
    workers: 1
