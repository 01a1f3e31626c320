# nuPlan, original split: the devkit's log lists. `val` (1,381 logs) and `test` (1,349) ship with the
# package; `train` is every log under the root in neither list (the devkit's 13,180 train logs when the
# root holds the whole release). logs also takes a text file (one log name per line) or a list.
name: nuplan
splits:
  train:
    _target_: trailtr_pl.sources.nuplan.NuPlanSource
    root: ${paths.data_root}/nuplan
    logs: train
    lane_margin_m: 30.0
    workers: 1
  val:
    _target_: trailtr_pl.sources.nuplan.NuPlanSource
    root: ${paths.data_root}/nuplan
    logs: val
    missing_logs: error        # skip: convert the val logs you have
    lane_margin_m: 30.0
    workers: 1
