# The training towns of sim_organic_plus_wide twice: whole (8 recordings of 15 minutes) and cut into
# 15 s recordings (8 per town, trailtr_pl.sources.windows), whose GT the data pipeline filters on the
# window's trails alone, as it does a real recording's. Augmented training draws each tile's recording
# uniformly, so 64 of 72 draws are short recordings. Validation and test: organic_5 and organic_6 whole.
#   python -m trailtr_pl.train experiment=quickstart dataset=sim_organic_plus_wide_short
# Measured (2026-12-21, 1,600 steps, seed 0; docs/sim_to_real.md "A simulated town as short recordings"): a loss
# everywhere. organic_5 28.5 AP, sim_organic_short 26.4, CommonRoad 13.8, AV2 17.5, against 46.7 / 31.7 /
# 23.8 / 23.8 for experiment=quickstart at the same steps and seed. A likely reading, not measured:
# trained mostly on GT that runs on past its trails, the model learns to draw lines its tiles give no
# evidence for. Kept to reproduce that row.
defaults:
  - sim_organic@organic
  - sim_organic_wide@wide
  - _self_

name: sim_organic_plus_wide_short
window:
  seconds: 15.0
  count: 8
  margin_s: 60.0
splits:
  train:
    _target_: trailtr_pl.sources.combined.CombinedSource
    sources:
      town: ${dataset.organic.splits.train}
      wide: ${dataset.wide.splits.train}
      town_short:
        _target_: trailtr_pl.sources.windows.RecordingWindowsSource
        source: ${dataset.organic.splits.train}
        seconds: ${dataset.window.seconds}
        count: ${dataset.window.count}
        margin_s: ${dataset.window.margin_s}
      wide_short:
        _target_: trailtr_pl.sources.windows.RecordingWindowsSource
        source: ${dataset.wide.splits.train}
        seconds: ${dataset.window.seconds}
        count: ${dataset.window.count}
        margin_s: ${dataset.window.margin_s}
  val: ${dataset.organic.splits.val}
  test: ${dataset.organic.splits.test}
