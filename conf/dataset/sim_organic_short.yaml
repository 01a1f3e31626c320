# sim_organic with validation and test towns seen as short recordings, the way the real samples see
# their streets: organic_5 and organic_6 each cut into 8 recordings of 15 s (trailtr_pl.sources.windows),
# so trails cover lanes over part of their length and the GT, filtered on a window's trails alone as a
# real recording's is, runs on past them. Training towns are sim_organic's, unchanged.
#   python -m trailtr_pl.evaluate ckpt=PATH dataset=sim_organic_short
# Why 15 s: the real samples' tracks last up to 10-16 s (track duration p95 10 s on CommonRoad, 15.5 s on AV2;
# README "Simulated training data against the real samples"). Measured (docs/sim_to_real.md "A simulated town as
# short recordings"): its ceilings (GT cut to the trails 71.5 AP, also on the ridge 53.5) lie by the real
# samples' (65.6 / 68.7 and 47.5 / 43.4), where the whole 15-minute organic_5 gives 86.1 / 66.7, and the
# learned model's lead over the baseline shrinks as on the real samples: quickstart_window at 3,200
# steps is +8.3 AP here (AV2 +7.0, CommonRoad +4.0) against +19.1 on organic_5 whole.
defaults:
  - sim_organic@organic
  - _self_

name: sim_organic_short
window:
  seconds: 15.0
  count: 8
  margin_s: 60.0          # the first and last minute of the 15 left out (traffic still filling or draining)
splits:
  train: ${dataset.organic.splits.train}
  val:
    _target_: trailtr_pl.sources.windows.RecordingWindowsSource
    source: ${dataset.organic.splits.val}
    seconds: ${dataset.window.seconds}
    count: ${dataset.window.count}
    margin_s: ${dataset.window.margin_s}
  test:
    _target_: trailtr_pl.sources.windows.RecordingWindowsSource
    source: ${dataset.organic.splits.test}
    seconds: ${dataset.window.seconds}
    count: ${dataset.window.count}
    margin_s: ${dataset.window.margin_s}
